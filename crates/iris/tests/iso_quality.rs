//! ISO/IEC 29794-6 quality on synthetic frames drawn directly (not through the recogniser): discs of known radii,
//! centres and grey levels, eyelids and masks of known area, histograms of known entropy, a sinusoid of known
//! kernel response and a texture under known blur; and the acceptance policy, in code and in settings files.

use std::f64::consts::PI;

use wfiris_iris::segment::{
    circularity_pct, iso_quality, sharpness_pct, sharpness_power, Bound, QualityPolicy,
    MASK_SPECULAR, SHARPNESS_C, SHARPNESS_KERNEL, SHARPNESS_STRIDE_PX,
};
use wfiris_iris::{
    Circle, Eyelid, GreyImage, IrisConfig, IrisError, Pipeline, Quality, Segmentation,
};

const W: usize = 400;
const H: usize = 300;
const PUPIL: Circle = Circle {
    x: 146.0,
    y: 142.0,
    r: 35.0,
};
const LIMBUS: Circle = Circle {
    x: 140.0,
    y: 150.0,
    r: 100.0,
};
const P: f32 = 0.1;
const I: f32 = 0.45;
const S: f32 = 0.8;

/// An image whose pixel (x, y) is the mean of `f` over 4×4 points of the pixel (edges anti-aliased).
fn render(w: usize, h: usize, f: impl Fn(f64, f64) -> f32) -> GreyImage {
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0f32;
            for j in 0..4 {
                for i in 0..4 {
                    let (sx, sy) = (
                        x as f64 + (i as f64 + 0.5) / 4.0 - 0.5,
                        y as f64 + (j as f64 + 0.5) / 4.0 - 0.5,
                    );
                    sum += f(sx, sy);
                }
            }
            data.push(sum / 16.0);
        }
    }
    GreyImage::new(w, h, data).unwrap()
}

fn inside(c: Circle, x: f64, y: f64) -> bool {
    (x - c.x as f64).powi(2) + (y - c.y as f64).powi(2) < (c.r as f64).powi(2)
}

/// Pupil of grey P inside an iris of grey I on a sclera of grey S.
fn eye() -> GreyImage {
    render(W, H, |x, y| {
        if inside(PUPIL, x, y) {
            P
        } else if inside(LIMBUS, x, y) {
            I
        } else {
            S
        }
    })
}

fn segmentation(w: usize, h: usize, pupil: Circle, limbus: Circle) -> Segmentation {
    Segmentation {
        pupil,
        limbus,
        upper_lid: None,
        lower_lid: None,
        noise: vec![0; w * h],
        width: w,
        quality: Quality {
            usable_iris_fraction: 1.0,
            pupil_iris_ratio: pupil.r / limbus.r,
            sharpness: 0.0,
            contrast: 0.0,
            iris_diameter_px: 2.0 * limbus.r,
            edge_blur_px: None,
        },
    }
}

fn close(got: f32, want: f64, tol: f64, what: &str) {
    assert!(
        (got as f64 - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

#[test]
fn geometry_and_contrasts_of_a_disc_pair_match_the_formulas() {
    let q = iso_quality(&eye(), &segmentation(W, H, PUPIL, LIMBUS)).unwrap();
    close(q.iris_radius_px, 100.0, 1e-6, "iris radius");
    close(q.pupil_iris_ratio_pct, 35.0, 1e-4, "pupil-iris ratio");
    // Centres 10 px apart (6, −8) on a radius of 100: 100·(1 − 10/100).
    close(q.iris_pupil_concentricity_pct, 90.0, 1e-4, "concentricity");
    // The left margin is the smallest: 140 + 0.5 − 100 = 40.5 px of the 0.6·100 wanted.
    close(
        q.margin_adequacy_pct,
        100.0 * 40.5 / 60.0,
        1e-3,
        "margin adequacy",
    );
    // Medians on 8-bit levels: S = 204, I = 114.75, P = 25.5.
    let (s, i, p) = (255.0 * S as f64, 255.0 * I as f64, 255.0 * P as f64);
    close(
        q.iris_sclera_contrast_pct,
        100.0 * (s - i) / (s + i - 2.0 * p),
        0.01,
        "iris-sclera contrast",
    );
    let weber = (i - p) / (20.0 + p);
    close(
        q.iris_pupil_contrast_pct,
        100.0 * weber / (0.75 + weber),
        0.01,
        "iris-pupil contrast",
    );
    close(q.usable_iris_area_pct, 100.0, 1e-4, "usable area");
    // A uniform iris uses one grey level; only its anti-aliased edge pixels have others.
    assert!(q.grey_scale_utilisation_bits < 0.25, "{q:?}");
    assert!(q.pupil_boundary_circularity_pct > 99.5, "{q:?}");
    assert_eq!(q.motion_blur, None);
    // Every field is reported, by its name with its unit.
    let json = serde_json::to_value(q).unwrap();
    for key in [
        "usable_iris_area_pct",
        "iris_sclera_contrast_pct",
        "iris_pupil_contrast_pct",
        "pupil_boundary_circularity_pct",
        "grey_scale_utilisation_bits",
        "iris_radius_px",
        "pupil_iris_ratio_pct",
        "iris_pupil_concentricity_pct",
        "margin_adequacy_pct",
        "sharpness_pct",
        "motion_blur",
    ] {
        assert!(json.get(key).is_some(), "{key} missing from {json}");
    }
}

#[test]
fn usable_area_discounts_an_eyelid_and_a_mask_of_known_area() {
    let mut seg = segmentation(W, H, PUPIL, LIMBUS);
    // A straight upper lid 49.5 px above the iris centre (rows 0..=100 hidden, the boundary at y = 100.5).
    seg.upper_lid = Some(Eyelid {
        apex_x: 140.0,
        apex_y: 100.5,
        curvature: 0.0,
    });
    // A 20 × 20 reflection wholly inside the iris, away from the pupil and the lid.
    for y in 160..180 {
        for x in 190..210 {
            seg.noise[y * W + x] = MASK_SPECULAR;
        }
    }
    let q = iso_quality(&eye(), &seg).unwrap();
    let (r, d) = (100.0f64, 49.5f64);
    let segment = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
    let annulus = PI * (r * r - 35.0 * 35.0);
    close(
        q.usable_iris_area_pct,
        100.0 * (1.0 - (segment + 400.0) / annulus),
        0.3,
        "usable area",
    );
    // The lid hides part of the sclera ring, not all: the contrasts keep their values.
    let (s, i, p) = (255.0 * S as f64, 255.0 * I as f64, 255.0 * P as f64);
    close(
        q.iris_sclera_contrast_pct,
        100.0 * (s - i) / (s + i - 2.0 * p),
        0.01,
        "iris-sclera contrast under a lid",
    );
}

#[test]
fn an_iris_cut_by_the_frame_is_not_usable_where_it_is_outside() {
    // The iris centre 50 px from the left edge: the part of the annulus beyond x = −0.5 is lost.
    let limbus = Circle {
        x: 50.0,
        y: 150.0,
        r: 100.0,
    };
    let pupil = Circle {
        x: 50.0,
        y: 150.0,
        r: 30.0,
    };
    let img = GreyImage::filled(W, H, I);
    let q = iso_quality(&img, &segmentation(W, H, pupil, limbus)).unwrap();
    let (r, d) = (100.0f64, 50.5f64);
    let lost = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
    let annulus = PI * (r * r - 30.0 * 30.0);
    close(
        q.usable_iris_area_pct,
        100.0 * (1.0 - lost / annulus),
        0.3,
        "usable area",
    );
    assert_eq!(q.margin_adequacy_pct, 0.0);
}

/// An image whose iris annulus (pixel centres, as the metric counts them) has grey level `level(x, y)` / 255.
fn iris_textured(level: impl Fn(usize, usize) -> u32) -> GreyImage {
    let mut data = vec![S; W * H];
    for y in 0..H {
        for x in 0..W {
            let (fx, fy) = (x as f64, y as f64);
            if inside(LIMBUS, fx, fy) && !inside(PUPIL, fx, fy) {
                data[y * W + x] = level(x, y) as f32 / 255.0;
            }
        }
    }
    GreyImage::new(W, H, data).unwrap()
}

#[test]
fn grey_scale_utilisation_is_the_entropy_of_the_iris_histogram() {
    let seg = segmentation(W, H, PUPIL, LIMBUS);
    // Two equally likely levels: 1 bit (a checkerboard over the annulus splits it within a pixel or two).
    let two = iso_quality(&iris_textured(|x, y| 100 + 50 * ((x + y) % 2) as u32), &seg).unwrap();
    close(two.grey_scale_utilisation_bits, 1.0, 1e-3, "two levels");
    // Every 8-bit level about equally often: 8 bits.
    let all = iso_quality(&iris_textured(|x, y| ((x + 7 * y) % 256) as u32), &seg).unwrap();
    assert!(all.grey_scale_utilisation_bits <= 8.0 + 1e-5, "{all:?}");
    close(all.grey_scale_utilisation_bits, 8.0, 0.02, "256 levels");
    // Four levels in equal shares: 2 bits; only the iris counts (the sclera here is one more level).
    let four = iso_quality(&iris_textured(|x, _| 60 + 20 * (x % 4) as u32), &seg).unwrap();
    close(four.grey_scale_utilisation_bits, 2.0, 2e-3, "four levels");
    // Masked pixels are not counted: mask every odd-level pixel of the checkerboard and one level is left.
    let mut masked = seg.clone();
    for y in 0..H {
        for x in 0..W {
            if (x + y) % 2 == 1 {
                masked.noise[y * W + x] = MASK_SPECULAR;
            }
        }
    }
    let one = iso_quality(
        &iris_textured(|x, y| 100 + 50 * ((x + y) % 2) as u32),
        &masked,
    )
    .unwrap();
    close(one.grey_scale_utilisation_bits, 0.0, 1e-6, "one level left");
}

/// An ellipse's radius from its centre at angle θ.
fn ellipse_radius(a: f64, b: f64, theta: f64) -> f64 {
    a * b / ((b * theta.cos()).powi(2) + (a * theta.sin()).powi(2)).sqrt()
}

#[test]
fn pupil_boundary_circularity_is_full_for_a_circle_and_lower_for_an_ellipse() {
    let (cx, cy, a, b) = (150.0f64, 150.0f64, 48.0f64, 36.0f64);
    let limbus = Circle {
        x: 150.0,
        y: 150.0,
        r: 110.0,
    };
    let img = render(W, H, |x, y| {
        if ((x - cx) / a).powi(2) + ((y - cy) / b).powi(2) < 1.0 {
            P
        } else if inside(limbus, x, y) {
            I
        } else {
            S
        }
    });
    let pupil = Circle {
        x: 150.0,
        y: 150.0,
        r: (a * b).sqrt() as f32,
    };
    let q = iso_quality(&img, &segmentation(W, H, pupil, limbus)).unwrap();
    // The formula on the ellipse's own radii at the same 128 angles…
    let radii: Vec<f64> = (0..128)
        .map(|n| ellipse_radius(a, b, 2.0 * PI * n as f64 / 128.0))
        .collect();
    let want = circularity_pct(&radii);
    close(
        q.pupil_boundary_circularity_pct,
        want as f64,
        0.5,
        "ellipse circularity",
    );
    // …and to first order r ≈ R(1 + ε cos 2θ), ε = (a − b)/(a + b): 100·(1 − ε/√2).
    let eps = (a - b) / (a + b);
    close(
        q.pupil_boundary_circularity_pct,
        100.0 * (1.0 - eps / 2f64.sqrt()),
        2.0,
        "first order",
    );
    // A circle of the same area scores (close to) 100.
    let circle = render(W, H, |x, y| {
        if inside(pupil, x, y) {
            P
        } else if inside(limbus, x, y) {
            I
        } else {
            S
        }
    });
    let round = iso_quality(&circle, &segmentation(W, H, pupil, limbus)).unwrap();
    assert!(round.pupil_boundary_circularity_pct > 99.5, "{round:?}");
    assert!(q.pupil_boundary_circularity_pct < round.pupil_boundary_circularity_pct - 5.0);
    assert_eq!(circularity_pct(&[40.0; 128]), 100.0);
}

/// The kernel's frequency response along x at `f` cycles/px (it is symmetric, so real).
fn kernel_response(f: f64) -> f64 {
    let mut h = 0.0;
    for row in SHARPNESS_KERNEL {
        for (j, &k) in row.iter().enumerate() {
            h += k as f64 * (2.0 * PI * f * (j as f64 - 4.0)).cos();
        }
    }
    h
}

#[test]
fn sharpness_of_a_sinusoid_is_its_analytic_kernel_power() {
    // 128 + 18·sin(2πx/10) on 8-bit levels: each response is 18·H(0.1)·sin(2πx/10); sampled every 4th column,
    // x mod 10 runs through 5 phases spaced 2·(2π/5), where sin² averages exactly 1/2.
    let (w, h, amplitude, period) = (208usize, 128usize, 18.0f64, 10.0f64);
    let data: Vec<f32> = (0..w * h)
        .map(|i| {
            let x = (i % w) as f64;
            ((128.0 + amplitude * (2.0 * PI * x / period).sin()) / 255.0) as f32
        })
        .collect();
    let img = GreyImage::new(w, h, data).unwrap();
    let samples = |n: usize| (n - 8).div_ceil(SHARPNESS_STRIDE_PX);
    assert_eq!(samples(w) % 5, 0);
    let response = amplitude * kernel_response(1.0 / period);
    let want = (samples(w) * samples(h)) as f64 * response * response / 2.0 / (w * h) as f64;
    let got = sharpness_power(&img);
    assert!((got / want - 1.0).abs() < 1e-3, "power {got}, want {want}");
    // Near the half-power constant, where the score is most sensitive.
    assert!((want / SHARPNESS_C - 1.0).abs() < 0.1, "{want}");
    let pct = 100.0 * want * want / (want * want + SHARPNESS_C * SHARPNESS_C);
    close(sharpness_pct(got), pct, 0.05, "sharpness");
    let q = iso_quality(
        &img,
        &segmentation(
            w,
            h,
            Circle {
                x: 104.0,
                y: 64.0,
                r: 10.0,
            },
            Circle {
                x: 104.0,
                y: 64.0,
                r: 40.0,
            },
        ),
    )
    .unwrap();
    close(q.sharpness_pct, pct, 0.05, "sharpness in IsoQuality");
    // A flat frame has none.
    assert_eq!(sharpness_power(&GreyImage::filled(64, 64, 0.5)), 0.0);
}

#[test]
fn sharpness_falls_with_every_step_of_gaussian_blur() {
    // A random texture, ±60 grey levels about 128.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let data: Vec<f32> = (0..256 * 256)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            ((128.0 + 120.0 * (u - 0.5)) / 255.0) as f32
        })
        .collect();
    let texture = GreyImage::new(256, 256, data).unwrap();
    let scores: Vec<(f32, f64, f32)> = [0.0f32, 0.5, 1.0, 1.5, 2.0, 3.0]
        .iter()
        .map(|&sigma| {
            let p = sharpness_power(&texture.blurred(sigma));
            (sigma, p, sharpness_pct(p))
        })
        .collect();
    for pair in scores.windows(2) {
        assert!(pair[1].1 < pair[0].1 && pair[1].2 < pair[0].2, "{scores:?}");
    }
    assert!(scores[0].2 > 50.0 && scores[5].2 < 1.0, "{scores:?}");
}

#[test]
fn the_recommended_policy_names_what_the_disc_pair_fails() {
    let q = iso_quality(&eye(), &segmentation(W, H, PUPIL, LIMBUS)).unwrap();
    let failures = QualityPolicy::default().check(&q);
    let names: Vec<&str> = failures.iter().map(|f| f.metric).collect();
    // A uniform iris has (nearly) 0 bits of grey scale, and its left margin is 67.5 % of the wanted one.
    assert_eq!(
        names,
        ["grey_scale_utilisation_bits", "margin_adequacy_pct"],
        "{failures:?}"
    );
    assert_eq!(failures[1].bound, Bound::Minimum);
    assert_eq!(failures[1].limit, 80.0);
    assert_eq!(
        failures[1].to_string(),
        "margin_adequacy_pct 67.50 is below the minimum 80"
    );
    assert!(QualityPolicy::none().check(&q).is_empty());
    let e = QualityPolicy::default()
        .accept(&q)
        .unwrap_err()
        .with_origin("eye.png");
    let text = e.to_string();
    assert!(
        text.starts_with("eye.png: refused by the quality policy: grey_scale_utilisation_bits ")
            && text.contains(
                "is below the minimum 6; margin_adequacy_pct 67.50 is below the minimum 80"
            )
            && !text.contains('\n'),
        "{text}"
    );
    // A maximum is checked as such.
    let p = QualityPolicy {
        max_pupil_iris_ratio_pct: Some(30.0),
        ..QualityPolicy::none()
    };
    let f = p.check(&q);
    assert_eq!(f.len(), 1);
    assert_eq!(f[0].bound, Bound::Maximum);
    assert!(
        f[0].to_string().contains("above the maximum 30"),
        "{}",
        f[0]
    );
}

#[test]
fn policy_limits_are_validated() {
    assert!(QualityPolicy::default().validate().is_ok());
    let bad = [
        QualityPolicy {
            min_sharpness_pct: Some(f32::NAN),
            ..QualityPolicy::none()
        },
        QualityPolicy {
            min_usable_iris_area_pct: Some(101.0),
            ..QualityPolicy::none()
        },
        QualityPolicy {
            min_grey_scale_utilisation_bits: Some(9.0),
            ..QualityPolicy::none()
        },
        QualityPolicy {
            min_iris_radius_px: Some(-1.0),
            ..QualityPolicy::none()
        },
        QualityPolicy {
            min_pupil_iris_ratio_pct: Some(60.0),
            max_pupil_iris_ratio_pct: Some(40.0),
            ..QualityPolicy::none()
        },
    ];
    for p in bad {
        let e = p.validate().unwrap_err();
        assert!(
            matches!(&e, IrisError::InvalidParameter { field, .. } if field.starts_with("quality.")),
            "{e:?}"
        );
    }
}

#[test]
fn the_quality_section_is_optional_checked_and_round_trips() {
    // Absent: no policy, as before.
    assert_eq!(IrisConfig::from_toml("", "s.toml").unwrap().quality, None);
    assert!(!IrisConfig::default().to_toml().contains("quality"));
    // Present and empty: the recommended limits.
    let cfg = IrisConfig::from_toml("[quality]\n", "s.toml").unwrap();
    assert_eq!(cfg.quality, Some(QualityPolicy::default()));
    // A limit added to the recommended ones, and only the limits given.
    let cfg = IrisConfig::from_toml("[quality]\nmin_iris_radius_px = 80\n", "s.toml").unwrap();
    let q = cfg.quality.clone().unwrap();
    assert_eq!(q.min_iris_radius_px, Some(80.0));
    assert_eq!(q.min_iris_pupil_contrast_pct, Some(30.0));
    let only = IrisConfig::from_toml(
        "[quality]\nrecommended = false\nmin_sharpness_pct = 20.5\n",
        "s.toml",
    )
    .unwrap();
    assert_eq!(
        only.quality,
        Some(QualityPolicy {
            min_sharpness_pct: Some(20.5),
            ..QualityPolicy::none()
        })
    );
    // --print-config's text reads back as the same settings.
    for c in [cfg, only] {
        let text = c.to_toml();
        assert_eq!(
            IrisConfig::from_toml(&text, "printed").unwrap(),
            c,
            "{text}"
        );
    }
    // Unknown keys and wrong types are errors naming the line; out-of-range values are refused by validate.
    let e = IrisConfig::from_toml("[quality]\nmin_focus = 3\n", "s.toml").unwrap_err();
    assert!(e.to_string().contains("s.toml: line 2"), "{e}");
    let e =
        IrisConfig::from_toml("[quality]\nmin_sharpness_pct = \"high\"\n", "s.toml").unwrap_err();
    assert!(e.to_string().contains("line 2"), "{e}");
    let nan = IrisConfig::from_toml("[quality]\nmin_sharpness_pct = nan\n", "s.toml").unwrap();
    let e = nan.validate().unwrap_err();
    assert!(e.to_string().contains("quality.min_sharpness_pct"), "{e}");
    assert!(Pipeline::new(nan).is_err());
}

#[test]
fn a_pipeline_with_a_policy_refuses_a_failing_frame_and_reports_without_one() {
    use wfiris_synth::{render as synth, EyeIdentity, SceneConfig, Side};
    let scene = SceneConfig::default();
    let (img, _) = synth(&EyeIdentity::new(scene.seed, 1, Side::Left), 1, &scene);
    let plain = Pipeline::new(IrisConfig::default()).unwrap();
    let enc = plain.encode(&img).unwrap();
    let q = iso_quality(&img, &enc.segmentation).unwrap();
    assert!(
        q.iris_radius_px > 10.0 && q.usable_iris_area_pct > 25.0,
        "{q:?}"
    );
    let strict = Pipeline::new(IrisConfig {
        quality: Some(QualityPolicy {
            min_iris_radius_px: Some(10_000.0),
            ..QualityPolicy::none()
        }),
        ..IrisConfig::default()
    })
    .unwrap();
    match strict.encode(&img) {
        Err(IrisError::QualityRejected { failures, .. }) => {
            assert_eq!(failures.len(), 1);
            assert_eq!(failures[0].metric, "iris_radius_px");
        }
        other => panic!("expected a quality refusal, got {other:?}"),
    }
    // The same frame encodes when the policy is not applied, with the same code as without a policy.
    assert_eq!(strict.encode_unchecked(&img).unwrap().code, enc.code);
}

#[test]
fn a_segmentation_not_of_the_image_is_refused() {
    let img = eye();
    let other = segmentation(W + 1, H, PUPIL, LIMBUS);
    assert!(matches!(
        iso_quality(&img, &other),
        Err(IrisError::InvalidParameter { .. })
    ));
    for bad in [
        Circle {
            x: f32::NAN,
            ..PUPIL
        },
        Circle { r: 0.0, ..PUPIL },
        Circle { r: 1e9, ..PUPIL },
    ] {
        let e = iso_quality(&img, &segmentation(W, H, bad, LIMBUS)).unwrap_err();
        assert!(e.to_string().starts_with("segmentation.pupil"), "{e}");
    }
}
