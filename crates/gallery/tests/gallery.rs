//! The gallery's promises: round trips, one transaction per enrolment, clear errors for locked, damaged and foreign
//! files and for damaged templates, and no loss of earlier enrolments in any of those cases.

use std::path::PathBuf;

use wfiris_gallery::{EnrolPolicy, Eye, Gallery, GalleryError};
use wfiris_iris::template::Template;
use wfiris_iris::IrisCode;

fn temp_db(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wfiris-gallery-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("g.db");
    let _ = std::fs::remove_file(&p);
    p
}

fn template(seed: usize) -> Template {
    let mut code = IrisCode::new(8, 128, 2);
    for c in 0..128 {
        code.set(c % 8, c, 0, (c * 7 + seed).is_multiple_of(3), true);
    }
    Template {
        encoder: "test".into(),
        code,
    }
}

#[test]
fn enrol_list_read_remove() {
    let db = temp_db("roundtrip");
    let mut g = Gallery::open(&db).unwrap();
    g.enroll(
        "alice",
        Eye::Left,
        &[
            ("a1.png".into(), template(1)),
            ("a2.png".into(), template(2)),
        ],
        EnrolPolicy::Append,
    )
    .unwrap();
    g.enroll(
        "bob",
        Eye::Right,
        &[("b1.png".into(), template(3))],
        EnrolPolicy::Append,
    )
    .unwrap();
    drop(g);
    let mut g = Gallery::open(&db).unwrap();
    let list = g.list().unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!((list[0].subject.as_str(), list[0].templates), ("alice", 2));
    let alice = g.templates(Some("alice"), None).unwrap();
    assert_eq!(alice[1].template, template(2));
    assert_eq!(g.remove("alice", Some(Eye::Left)).unwrap(), 2);
    assert!(matches!(
        g.remove("alice", None),
        Err(GalleryError::NotFound(_))
    ));
    assert!(g.contains("bob").unwrap());
}

#[test]
fn a_locked_gallery_is_a_clear_error_and_keeps_earlier_enrolments() {
    let db = temp_db("locked");
    let mut g = Gallery::open(&db).unwrap();
    g.enroll(
        "alice",
        Eye::Left,
        &[("a1.png".into(), template(1))],
        EnrolPolicy::Append,
    )
    .unwrap();
    // Another process holds the write lock.
    let other = rusqlite::Connection::open(&db).unwrap();
    other.execute_batch("BEGIN EXCLUSIVE").unwrap();
    let e = g
        .enroll(
            "bob",
            Eye::Left,
            &[("b1.png".into(), template(2))],
            EnrolPolicy::Append,
        )
        .unwrap_err();
    assert!(matches!(e, GalleryError::Locked(_)), "{e}");
    assert!(e.to_string().contains("locked"), "{e}");
    other.execute_batch("ROLLBACK").unwrap();
    drop(other);
    assert_eq!(g.templates(None, None).unwrap().len(), 1);
    g.enroll(
        "bob",
        Eye::Left,
        &[("b1.png".into(), template(2))],
        EnrolPolicy::Append,
    )
    .unwrap();
    assert_eq!(g.list().unwrap().len(), 2);
}

#[test]
fn damaged_and_foreign_files_are_refused_without_touching_them() {
    let db = temp_db("damaged");
    std::fs::write(
        &db,
        b"this is not an sqlite database, it is a text file that got the wrong name",
    )
    .unwrap();
    let before = std::fs::read(&db).unwrap();
    let e = Gallery::open(&db).err().expect("refused");
    assert!(matches!(e, GalleryError::Damaged { .. }), "{e}");
    assert_eq!(
        std::fs::read(&db).unwrap(),
        before,
        "the file must be left as it was"
    );

    let foreign = temp_db("foreign");
    rusqlite::Connection::open(&foreign)
        .unwrap()
        .execute_batch("CREATE TABLE t (x)")
        .unwrap();
    let e = Gallery::open(&foreign).err().expect("refused");
    assert!(e.to_string().contains("another application"), "{e}");

    // A gallery cut in half: refused (or unreadable), and a copy made before is intact.
    let good = temp_db("truncated");
    {
        let mut g = Gallery::open(&good).unwrap();
        for i in 0..50 {
            g.enroll(
                &format!("s{i}"),
                Eye::Left,
                &[("x.png".into(), template(i))],
                EnrolPolicy::Append,
            )
            .unwrap();
        }
    }
    let cut = good.with_file_name("cut.db");
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let result = Gallery::open(&cut).and_then(|g| g.templates(None, None));
    assert!(result.is_err(), "a truncated gallery must not read as fine");
    assert_eq!(Gallery::open(&good).unwrap().list().unwrap().len(), 50);
}

#[test]
fn a_damaged_template_names_its_row() {
    let db = temp_db("badtemplate");
    let mut g = Gallery::open(&db).unwrap();
    let ids = g
        .enroll(
            "alice",
            Eye::Left,
            &[("a1.png".into(), template(1))],
            EnrolPolicy::Append,
        )
        .unwrap();
    let raw = rusqlite::Connection::open(&db).unwrap();
    raw.execute(
        "UPDATE templates SET template = substr(template, 1, 40) WHERE id = ?1",
        [ids[0]],
    )
    .unwrap();
    let e = g.templates(Some("alice"), None).unwrap_err();
    assert!(
        matches!(e, GalleryError::BadTemplate { row, .. } if row == ids[0]),
        "{e}"
    );
    assert!(
        e.to_string().contains("truncated") || e.to_string().contains("checksum"),
        "{e}"
    );
}

#[test]
fn bad_subject_ids_and_eyes_are_refused() {
    let db = temp_db("ids");
    let mut g = Gallery::open(&db).unwrap();
    assert!(g
        .enroll(
            "",
            Eye::Left,
            &[("x".into(), template(1))],
            EnrolPolicy::Append
        )
        .is_err());
    assert!(g
        .enroll(
            "a\nb",
            Eye::Left,
            &[("x".into(), template(1))],
            EnrolPolicy::Append
        )
        .is_err());
    assert!(Eye::parse("middle").is_err());
    assert!(g.list().unwrap().is_empty());
}

#[test]
fn a_gallery_holds_codes_of_one_descriptor() {
    let db = temp_db("one-descriptor");
    let mut g = Gallery::open(&db).unwrap();
    let other = |seed| Template {
        encoder: "hilbert;other".into(),
        ..template(seed)
    };
    g.enroll(
        "a",
        Eye::Left,
        &[("a1".into(), template(1))],
        EnrolPolicy::New,
    )
    .unwrap();
    // Not beside another identity's codes, nor appended to its own.
    for (id, policy) in [("b", EnrolPolicy::New), ("a", EnrolPolicy::Append)] {
        let e = g
            .enroll(id, Eye::Left, &[("x".into(), other(2))], policy)
            .unwrap_err();
        assert!(
            matches!(
                e,
                GalleryError::Invalid {
                    field: "settings",
                    ..
                }
            ),
            "{e}"
        );
    }
    // Replacing the only enrolment with codes of new settings changes what the gallery holds.
    g.enroll(
        "a",
        Eye::Left,
        &[("a2".into(), other(3))],
        EnrolPolicy::Replace,
    )
    .unwrap();
    assert_eq!(
        g.templates(None, None).unwrap()[0].template.encoder,
        "hilbert;other"
    );
    std::fs::remove_file(&db).ok();
}
