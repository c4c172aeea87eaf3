//! `wfiris simulate`: the JSON of the single-eye and population modes on short runs, and bad input.

mod common;

use common::{assert_bad_input, scratch, wfiris};

fn json(args: &[&str]) -> serde_json::Value {
    let out = wfiris(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn single_eye_run_reports_the_enrolled_eye_above_the_impostor_at_focus_only() {
    let v = json(&[
        "simulate",
        "--optics",
        "traditional",
        "--distances-in",
        "18,21.5",
        "--trials",
        "2",
        "--format",
        "json",
    ]);
    let cam = &v["cameras"][0];
    assert_eq!(cam["optics"], "traditional");
    assert_eq!(cam["decode"], "none");
    let rows = cam["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let (far, focus) = (&rows[0], &rows[1]);
    assert_eq!(focus["distance_in"], 21.5);
    // 11.6 waves of defocus at 18 in: no recognisable iris; in focus, the enrolled eye matches, the other does not.
    assert!(far["enrolled_mean"].as_f64().unwrap() < 0.3);
    assert!(focus["enrolled_min"].as_f64().unwrap() > 0.6);
    assert!(focus["impostor_max"].as_f64().unwrap() < 0.3);
    assert_eq!(
        cam["dof_in"], 0.0,
        "a single passing distance has no extent"
    );
    assert_eq!(cam["dof_range_in"][0], 21.5);
    assert!(cam["best_focus_ratio"].as_f64().unwrap() > 2.0);
}

#[test]
fn population_run_reports_fnmr_per_distance_and_the_range() {
    let dir = scratch("population");
    let plot = dir.join("fnmr.png");
    let v = json(&[
        "simulate",
        "--optics",
        "traditional",
        "--population",
        "4",
        "--trials",
        "1",
        "--distances-in",
        "21:22:0.5",
        "--format",
        "json",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(v["population"], "4 synthetic eyes");
    let cam = &v["cameras"][0];
    assert_eq!(cam["eyes"], 4);
    assert_eq!(cam["fmr"], 0.001);
    assert_eq!(cam["max_fnmr"], 0.01);
    let rows = cam["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        assert_eq!(r["genuine_comparisons"], 4);
        assert_eq!(r["impostor_comparisons"], 12);
        assert_eq!(r["fnmr_at_fmr"], 0.0, "{r}");
        assert!(r["genuine_mean"].as_f64().unwrap() > r["impostor_mean"].as_f64().unwrap() + 0.4);
    }
    assert_eq!(cam["depth_in"], 1.0);
    assert!(std::fs::metadata(&plot).unwrap().len() > 1000);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_population_enrolled_with_three_captures_scores_each_probe_against_the_best_of_them() {
    let run = |n: &str| {
        json(&[
            "simulate",
            "--optics",
            "traditional",
            "--population",
            "4",
            "--trials",
            "2",
            "--distances-in",
            "19:24:2.5",
            "--enrol-captures",
            n,
            "--format",
            "json",
        ])
    };
    let (one, three) = (run("1"), run("3"));
    assert_eq!(three["cameras"][0]["enrol_captures"], 3);
    let rows = |v: &serde_json::Value| v["cameras"][0]["rows"].as_array().unwrap().clone();
    for (a, b) in rows(&one).iter().zip(rows(&three).iter()) {
        // The first of the three templates is the single enrolment's capture, and an identity's score is the best
        // over its templates: no mean score can fall, and the others' captures raise them.
        for key in ["genuine_mean", "impostor_mean"] {
            let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            assert!(
                y > x,
                "{key} at {}: {x} with one template, {y} with three",
                a["distance_in"]
            );
        }
        assert_eq!(a["genuine_comparisons"], b["genuine_comparisons"]);
    }
}

#[test]
fn bad_simulation_input_is_refused_with_one_line() {
    let dir = scratch("simulate-bad");
    assert_bad_input(&wfiris(&["simulate", "--trials", "0"]), "--trials");
    assert_bad_input(
        &wfiris(&["simulate", "--population", "4", "--enrol-captures", "0"]),
        "--enrol-captures",
    );
    assert_bad_input(
        &wfiris(&["simulate", "--population", "4", "--enrol-captures", "17"]),
        "--enrol-captures",
    );
    assert_bad_input(&wfiris(&["simulate", "--population", "1"]), "at least 2");
    assert_bad_input(
        &wfiris(&["simulate", "--population", "4", "--fmr", "0"]),
        "--fmr",
    );
    assert_bad_input(
        &wfiris(&["simulate", "--population", "4", "--max-fnmr", "1.5"]),
        "--max-fnmr",
    );
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--population",
            dir.join("missing").to_str().unwrap(),
        ]),
        "--population",
    );
    std::fs::create_dir_all(dir.join("empty/eye1")).unwrap();
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--population",
            dir.join("empty").to_str().unwrap(),
        ]),
        "at least 2",
    );
    assert_bad_input(
        &wfiris(&["simulate", "--eyes", dir.to_str().unwrap()]),
        "--enrolled",
    );
    assert_bad_input(
        &wfiris(&["simulate", "--distances-in", "18:28:0"]),
        "--distances-in",
    );
    assert_bad_input(&wfiris(&["simulate", "--decode", "magic"]), "--decode");
    std::fs::remove_dir_all(&dir).ok();
}
