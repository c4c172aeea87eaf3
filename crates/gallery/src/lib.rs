//! The enrolment gallery: iris templates in one SQLite file (WAL journal, full sync), one transaction per
//! enrolment so that an interrupted enrolment stores nothing of itself and loses nothing stored before.
//!
//! A [`Gallery`] stores [`Template`]s per subject and [`Eye`] ([`Gallery::enroll`]) and gives them back as
//! [`StoredTemplate`]s; [`matching::verify`] (1:1) and [`matching::identify`] (1:N) compare a probe with them.
//!
//! ```
//! use wfiris_gallery::{matching, Eye, Gallery};
//! use wfiris_iris::template::Template;
//! use wfiris_iris::{IrisCode, MatchConfig, Probe};
//!
//! let path = std::env::temp_dir().join(format!("wfiris-doc-{}.db", std::process::id()));
//! let mut g = Gallery::open(&path).unwrap();
//! // A code with every bit valid, alternating ones and zeros.
//! let mut code = IrisCode::new(8, 128, 2);
//! for r in 0..8 { for c in 0..128 { for b in 0..2 { code.set(r, c, b, (r + c + b) % 2 == 0, true); } } }
//! let t = Template { encoder: "doc".into(), code: code.clone() };
//! g.enroll("alice", Eye::Left, &[("a.png".into(), t)]).unwrap();
//! let stored = g.templates(Some("alice"), None).unwrap();
//! let cfg = MatchConfig::default();
//! let v = matching::verify("alice", &stored, &Probe::new(&code, cfg.max_shift), "doc", &cfg).unwrap();
//! assert!(v.accepted && v.score == 1.0);
//! // Codes of another encoder are not compared.
//! assert!(matching::verify("alice", &stored, &Probe::new(&code, 0), "other", &cfg).is_err());
//! std::fs::remove_file(&path).ok();
//! ```

pub mod matching;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{params, Connection, ErrorCode, OptionalExtension};
use serde::Serialize;
use wfiris_iris::template::Template;
use wfiris_iris::Pipeline;

/// 'WFIR', stored as the database's application id so that other SQLite files are recognised as foreign.
const APPLICATION_ID: i32 = 0x5746_4952;
const SCHEMA_VERSION: i32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum GalleryError {
    #[error("{0}: the gallery is locked by another process (try again when it has finished)")]
    Locked(PathBuf),
    #[error("{path}: damaged or not a wfiris gallery ({reason})")]
    Damaged { path: PathBuf, reason: String },
    #[error("no enrolment for '{0}'")]
    NotFound(String),
    #[error("invalid {field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error("{path}: stored template {row} is unreadable: {reason}")]
    BadTemplate {
        path: PathBuf,
        row: i64,
        reason: String,
    },
    #[error("{path}: {reason}")]
    Database { path: PathBuf, reason: String },
    /// An image to enrol could not be read or encoded.
    #[error(transparent)]
    Recognition(#[from] wfiris_iris::IrisError),
    /// A stored template cannot be compared with the probe (another encoder, another size).
    #[error("template {row}: {reason}")]
    Incompatible { row: i64, reason: String },
}

pub type Result<T> = std::result::Result<T, GalleryError>;

/// Which eye a template is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Eye {
    Left,
    Right,
}

impl Eye {
    pub fn parse(text: &str) -> Result<Self> {
        match text.to_ascii_lowercase().as_str() {
            "left" | "l" => Ok(Eye::Left),
            "right" | "r" => Ok(Eye::Right),
            other => Err(GalleryError::Invalid {
                field: "eye",
                reason: format!("'{other}' (use left or right)"),
            }),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Eye::Left => "left",
            Eye::Right => "right",
        }
    }
}

/// A template read back from the gallery.
#[derive(Debug, Clone)]
pub struct StoredTemplate {
    pub row: i64,
    pub subject: String,
    pub eye: Eye,
    pub source: String,
    pub template: Template,
}

/// One line of [`Gallery::list`].
#[derive(Debug, Clone, Serialize)]
pub struct EnrolmentSummary {
    pub subject: String,
    pub eye: Eye,
    pub templates: u32,
    pub enrolled_at: String,
}

pub struct Gallery {
    path: PathBuf,
    conn: Connection,
}

impl Gallery {
    /// Opens (creating if needed) a gallery file.
    pub fn open(path: &Path) -> Result<Self> {
        let conn = Connection::open(path).map_err(|e| classify(path, e))?;
        let g = Gallery {
            path: path.to_path_buf(),
            conn,
        };
        g.conn
            .busy_timeout(Duration::from_millis(1500))
            .map_err(|e| g.err(e))?;
        g.init()?;
        Ok(g)
    }

    fn err(&self, e: rusqlite::Error) -> GalleryError {
        classify(&self.path, e)
    }

    fn init(&self) -> Result<()> {
        let app: i32 = self
            .conn
            .query_row("PRAGMA application_id", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        let tables: i64 = self
            .conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
                [],
                |r| r.get(0),
            )
            .map_err(|e| self.err(e))?;
        if tables > 0 && app != APPLICATION_ID {
            return Err(GalleryError::Damaged {
                path: self.path.clone(),
                reason: "an SQLite database of another application".into(),
            });
        }
        // WAL: readers never block the writer, and a crash leaves the last committed state.
        self.conn
            .query_row("PRAGMA journal_mode = WAL", [], |_| Ok(()))
            .map_err(|e| self.err(e))?;
        self.conn
            .execute_batch(&format!(
                "PRAGMA synchronous = FULL;
                 PRAGMA foreign_keys = ON;
                 CREATE TABLE IF NOT EXISTS templates (
                     id INTEGER PRIMARY KEY,
                     subject TEXT NOT NULL,
                     eye TEXT NOT NULL CHECK (eye IN ('left', 'right')),
                     source TEXT NOT NULL,
                     encoder TEXT NOT NULL,
                     enrolled_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
                     template BLOB NOT NULL
                 );
                 CREATE INDEX IF NOT EXISTS templates_subject ON templates (subject, eye);
                 PRAGMA application_id = {APPLICATION_ID};
                 PRAGMA user_version = {SCHEMA_VERSION};"
            ))
            .map_err(|e| self.err(e))?;
        let check: String = self
            .conn
            .query_row("PRAGMA quick_check", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if check != "ok" {
            return Err(GalleryError::Damaged {
                path: self.path.clone(),
                reason: check,
            });
        }
        Ok(())
    }

    /// Stores templates of one eye in one transaction: all of them or, on any failure, none.
    pub fn enroll(
        &mut self,
        subject: &str,
        eye: Eye,
        templates: &[(String, Template)],
    ) -> Result<Vec<i64>> {
        check_subject(subject)?;
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| classify(&path, e))?;
        let mut ids = Vec::with_capacity(templates.len());
        for (source, t) in templates {
            tx.execute(
                "INSERT INTO templates (subject, eye, source, encoder, template) VALUES (?1, ?2, ?3, ?4, ?5)",
                params![subject, eye.as_str(), source, t.encoder, t.to_bytes()],
            )
            .map_err(|e| classify(&path, e))?;
            ids.push(tx.last_insert_rowid());
        }
        tx.commit().map_err(|e| classify(&path, e))?;
        Ok(ids)
    }

    /// Encodes the image files `images` with `pipeline` (on all cores) and enrols them as templates of one eye —
    /// all or none: one image that cannot be read or encoded refuses the enrolment before the database is touched.
    pub fn enroll_images(
        &mut self,
        subject: &str,
        eye: Eye,
        pipeline: &Pipeline,
        images: &[PathBuf],
    ) -> Result<Vec<i64>> {
        use rayon::prelude::*;
        let encoder = pipeline.encoder().descriptor();
        let templates = images
            .par_iter()
            .map(|p| {
                let code = pipeline.encode_file(p)?.code;
                let encoder = encoder.clone();
                Ok((p.display().to_string(), Template { encoder, code }))
            })
            .collect::<Result<Vec<_>>>()?;
        self.enroll(subject, eye, &templates)
    }

    /// Every template, or those of one subject (and eye).
    pub fn templates(
        &self,
        subject: Option<&str>,
        eye: Option<Eye>,
    ) -> Result<Vec<StoredTemplate>> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT id, subject, eye, source, template FROM templates
                 WHERE (?1 IS NULL OR subject = ?1) AND (?2 IS NULL OR eye = ?2) ORDER BY id",
            )
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(params![subject, eye.map(Eye::as_str)], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, Vec<u8>>(4)?,
                ))
            })
            .map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for row in rows {
            let (id, subject, eye, source, blob) = row.map_err(|e| self.err(e))?;
            let template = Template::from_bytes(&blob).map_err(|e| GalleryError::BadTemplate {
                path: self.path.clone(),
                row: id,
                reason: e.to_string(),
            })?;
            out.push(StoredTemplate {
                row: id,
                subject,
                eye: Eye::parse(&eye)?,
                source,
                template,
            });
        }
        Ok(out)
    }

    /// Enrolled eyes with their template counts.
    pub fn list(&self) -> Result<Vec<EnrolmentSummary>> {
        let mut stmt = self
            .conn
            .prepare("SELECT subject, eye, count(*), min(enrolled_at) FROM templates GROUP BY subject, eye ORDER BY subject, eye")
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, u32>(2)?,
                    r.get::<_, String>(3)?,
                ))
            })
            .map_err(|e| self.err(e))?;
        rows.map(|row| {
            let (subject, eye, templates, enrolled_at) = row.map_err(|e| self.err(e))?;
            Ok(EnrolmentSummary {
                subject,
                eye: Eye::parse(&eye)?,
                templates,
                enrolled_at,
            })
        })
        .collect()
    }

    /// Removes a subject's templates (one eye or both); returns how many.
    pub fn remove(&mut self, subject: &str, eye: Option<Eye>) -> Result<usize> {
        let n = self
            .conn
            .execute(
                "DELETE FROM templates WHERE subject = ?1 AND (?2 IS NULL OR eye = ?2)",
                params![subject, eye.map(Eye::as_str)],
            )
            .map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(GalleryError::NotFound(subject.to_string()));
        }
        Ok(n)
    }

    /// Whether a subject has any template.
    pub fn contains(&self, subject: &str) -> Result<bool> {
        self.conn
            .query_row(
                "SELECT 1 FROM templates WHERE subject = ?1 LIMIT 1",
                params![subject],
                |_| Ok(()),
            )
            .optional()
            .map(|r| r.is_some())
            .map_err(|e| self.err(e))
    }
}

fn check_subject(subject: &str) -> Result<()> {
    if subject.trim().is_empty() || subject.len() > 256 || subject.chars().any(|c| c.is_control()) {
        return Err(GalleryError::Invalid {
            field: "id",
            reason: "must be 1–256 printable characters".into(),
        });
    }
    Ok(())
}

fn classify(path: &Path, e: rusqlite::Error) -> GalleryError {
    let path = path.to_path_buf();
    match e.sqlite_error_code() {
        Some(ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked) => GalleryError::Locked(path),
        Some(ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt) => GalleryError::Damaged {
            path,
            reason: e.to_string(),
        },
        _ => GalleryError::Database {
            path,
            reason: e.to_string(),
        },
    }
}
