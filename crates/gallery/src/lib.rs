//! The enrolment gallery: iris templates in one SQLite file (WAL journal, full sync), one transaction per
//! enrolment so that an interrupted enrolment stores nothing of itself and loses nothing stored before.
//!
//! A [`Gallery`] stores [`Template`]s per subject and [`Eye`] ([`Gallery::enroll`]) and gives them back as
//! [`StoredTemplate`]s; [`matching::verify`] (1:1) and [`matching::identify`] (1:N) compare a probe with them.
//!
//! ```
//! use wfiris_gallery::{matching, EnrolPolicy, Eye, Gallery};
//! use wfiris_iris::template::Template;
//! use wfiris_iris::{IrisCode, MatchConfig, Probe};
//!
//! let path = std::env::temp_dir().join(format!("wfiris-doc-{}.db", std::process::id()));
//! let mut g = Gallery::open(&path).unwrap();
//! // A code with every bit valid, alternating ones and zeros.
//! let mut code = IrisCode::new(8, 128, 2);
//! for r in 0..8 { for c in 0..128 { for b in 0..2 { code.set(r, c, b, (r + c + b) % 2 == 0, true); } } }
//! let t = Template { encoder: "doc".into(), code: code.clone() };
//! g.enroll("alice", Eye::Left, &[("a.png".into(), t)], EnrolPolicy::New).unwrap();
//! let stored = g.templates(Some("alice"), None).unwrap();
//! let cfg = MatchConfig::default();
//! let v = matching::verify("alice", &stored, &Probe::new(&code, cfg.max_shift), "doc", &cfg).unwrap();
//! assert!(v.accepted && v.score == 1.0);
//! // Codes of another encoder are not compared.
//! assert!(matching::verify("alice", &stored, &Probe::new(&code, 0), "other", &cfg).is_err());
//! drop(g); // closed first, so that SQLite removes its -wal and -shm files
//! std::fs::remove_file(&path).ok();
//! ```

pub mod matching;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{params, Connection, ErrorCode, OpenFlags, OptionalExtension, TransactionBehavior};
use serde::Serialize;
use wfiris_iris::template::Template;
use wfiris_iris::{GreyImage, Pipeline};

/// 'WFIR', stored as the database's application id so that other SQLite files are recognised as foreign.
const APPLICATION_ID: i32 = 0x5746_4952;
/// Schema 2 adds each template's camera and decoding ([`Provenance`]); a schema-1 gallery is read as it is (its
/// templates' provenance unknown) and upgraded in place when opened for writing.
const SCHEMA_VERSION: i32 = 2;

/// Largest stored template read, bytes: a template's code and mask are at most 2 × 65,536 words (docs/formats.md).
pub const MAX_TEMPLATE_BYTES: i64 = 2 << 20;

/// Templates an eye should hold: probes are scored against the best of them, and on the 60 CASIA-IrisV1 eyes through
/// `traditional` at focus one capture left FNMR 4.2 % at FMR 1e-3 where three gave 0 of 240 (docs/simulation.md,
/// Populations). Fewer are stored as given; `wfiris enroll` says so.
pub const RECOMMENDED_TEMPLATES_PER_EYE: usize = 3;

#[derive(Debug, thiserror::Error)]
pub enum GalleryError {
    #[error("{0}: the gallery is locked by another process (try again when it has finished)")]
    Locked(PathBuf),
    #[error("{path}: damaged or not a wfiris gallery ({reason})")]
    Damaged { path: PathBuf, reason: String },
    /// A gallery written by a later wfiris, whose schema this one does not read: not damaged, and not written to.
    #[error("{}: written by a newer wfiris (gallery schema {found}; this version reads up to {reads}): open it with that version", path.display())]
    NewerSchema {
        path: PathBuf,
        found: i32,
        reads: i32,
    },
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
    /// The eye is enrolled already and the enrolment neither appends nor replaces.
    #[error("'{subject}' ({}) is enrolled already: append to the enrolment or replace it", eye.as_str())]
    Exists { subject: String, eye: Eye },
    /// The same image twice in one enrolment.
    #[error("{image} is the same image as {other}, already in this enrolment")]
    Duplicate { image: String, other: String },
    /// The gallery path is not a regular file (a folder, a device) or does not exist for reading.
    #[error("{}: {reason}", path.display())]
    NotAGallery { path: PathBuf, reason: String },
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

/// Which camera and decoding a template's image came from: none for an image file used as it is (or a template of
/// a schema-1 gallery, which did not record it).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Provenance {
    /// The camera whose raw frame was decoded (its name).
    pub optics: Option<String>,
    /// How it was decoded: the mode and the distance estimate.
    pub decoding: Option<String>,
}

impl Provenance {
    /// The provenance in columns `i` (optics) and `i + 1` (decoding) of a row.
    fn at(r: &rusqlite::Row<'_>, i: usize) -> rusqlite::Result<Self> {
        Ok(Provenance {
            optics: r.get(i)?,
            decoding: r.get(i + 1)?,
        })
    }

    /// One line: `wfc-cubic, bank3 …`, or `image` for an image used as it is.
    pub fn describe(&self) -> String {
        match (&self.optics, &self.decoding) {
            (None, _) => "image".into(),
            (Some(o), None) => o.clone(),
            (Some(o), Some(d)) => format!("{o}, {d}"),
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
    pub provenance: Provenance,
}

/// One line of [`Gallery::list`].
#[derive(Debug, Clone, Serialize)]
pub struct EnrolmentSummary {
    pub subject: String,
    pub eye: Eye,
    pub templates: u32,
    pub enrolled_at: String,
    /// The cameras and decodings of its templates ([`Provenance::describe`]), each once.
    pub captured_by: Vec<String>,
}

pub struct Gallery {
    path: PathBuf,
    conn: Connection,
    /// The schema read: 1 has no provenance columns.
    schema: i32,
}

/// How an enrolment treats an eye that is enrolled already.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnrolPolicy {
    /// Refuse it (the default: a second enrolment of one eye is a mistake more often than not).
    #[default]
    New,
    /// Add the new templates to the ones it has.
    Append,
    /// Remove the ones it has and store the new ones, in one transaction.
    Replace,
}

/// The columns of the templates table in schema 1; schema 2 adds [`PROVENANCE_COLUMNS`].
const COLUMNS: [&str; 7] = [
    "id",
    "subject",
    "eye",
    "source",
    "encoder",
    "enrolled_at",
    "template",
];
const PROVENANCE_COLUMNS: [&str; 2] = ["optics", "decoding"];

impl Gallery {
    /// Opens a gallery file for enrolment and removal, creating it if needed (an existing empty file becomes a
    /// gallery; a file of another kind is refused untouched).
    pub fn open(path: &Path) -> Result<Self> {
        check_file(path, false)?;
        let conn = Connection::open(path).map_err(|e| classify(path, e))?;
        let mut g = Gallery {
            path: path.to_path_buf(),
            conn,
            schema: SCHEMA_VERSION,
        };
        g.conn
            .busy_timeout(Duration::from_millis(1500))
            .map_err(|e| g.err(e))?;
        g.init()?;
        Ok(g)
    }

    /// Opens an existing gallery for reading only — listing, verification, identification — without writing a
    /// byte: a read-only file, or one in a read-only folder, can be read; a missing file is not created; a file
    /// that is not a gallery is refused as it is.
    pub fn open_read_only(path: &Path) -> Result<Self> {
        check_file(path, true)?;
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_NO_MUTEX
            | OpenFlags::SQLITE_OPEN_URI;
        let open = |immutable: bool| -> Result<Gallery> {
            let uri = format!(
                "file:{}{}",
                uri_path(path),
                if immutable { "?immutable=1" } else { "" }
            );
            let conn = Connection::open_with_flags(uri, flags).map_err(|e| classify(path, e))?;
            let mut g = Gallery {
                path: path.to_path_buf(),
                conn,
                schema: SCHEMA_VERSION,
            };
            g.conn
                .busy_timeout(Duration::from_millis(1500))
                .map_err(|e| g.err(e))?;
            g.check_schema()?;
            Ok(g)
        };
        match open(false) {
            // A WAL gallery needs its shared-memory file to be read; where neither it nor its folder can be
            // written (a read-only copy), SQLite reads the file as immutable instead.
            Err(GalleryError::Database { .. }) if !writable(path) => open(true),
            other => other,
        }
    }

    fn err(&self, e: rusqlite::Error) -> GalleryError {
        classify(&self.path, e)
    }

    fn damaged(&self, reason: impl Into<String>) -> GalleryError {
        GalleryError::Damaged {
            path: self.path.clone(),
            reason: reason.into(),
        }
    }

    /// Checks, without writing, that the file is a wfiris gallery of a schema this version reads, and notes which.
    fn check_schema(&mut self) -> Result<()> {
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
        if tables == 0 {
            return Err(self.damaged("an empty file, not a gallery"));
        }
        if app != APPLICATION_ID {
            return Err(self.damaged("an SQLite database of another application"));
        }
        let version: i32 = self
            .conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if version > SCHEMA_VERSION {
            return Err(GalleryError::NewerSchema {
                path: self.path.clone(),
                found: version,
                reads: SCHEMA_VERSION,
            });
        }
        self.schema = version.max(1);
        let mut stmt = self
            .conn
            .prepare("SELECT name FROM pragma_table_info('templates')")
            .map_err(|e| self.err(e))?;
        let columns: Vec<String> = stmt
            .query_map([], |r| r.get(0))
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))?;
        let provenance = if self.schema >= 2 {
            &PROVENANCE_COLUMNS[..]
        } else {
            &[]
        };
        if let Some(missing) = COLUMNS
            .iter()
            .chain(provenance)
            .find(|c| !columns.iter().any(|x| x == *c))
        {
            return Err(self.damaged(format!("the templates table has no column '{missing}'")));
        }
        let check: String = self
            .conn
            .query_row("PRAGMA quick_check", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if check != "ok" {
            return Err(self.damaged(check));
        }
        Ok(())
    }

    fn init(&mut self) -> Result<()> {
        let tables: i64 = self
            .conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
                [],
                |r| r.get(0),
            )
            .map_err(|e| self.err(e))?;
        if tables > 0 {
            // An existing file is checked before anything is written to it; a schema-1 gallery gains the
            // provenance columns (its templates' unknown), all in one transaction.
            self.check_schema()?;
            if self.schema < SCHEMA_VERSION {
                self.conn
                    .execute_batch(&format!(
                        "BEGIN IMMEDIATE;
                         ALTER TABLE templates ADD COLUMN optics TEXT;
                         ALTER TABLE templates ADD COLUMN decoding TEXT;
                         PRAGMA user_version = {SCHEMA_VERSION};
                         COMMIT;"
                    ))
                    .map_err(|e| {
                        let _ = self.conn.execute_batch("ROLLBACK");
                        self.err(e)
                    })?;
                self.check_schema()?;
            }
            return Ok(());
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
                     template BLOB NOT NULL,
                     optics TEXT,
                     decoding TEXT
                 );
                 CREATE INDEX IF NOT EXISTS templates_subject ON templates (subject, eye);
                 PRAGMA application_id = {APPLICATION_ID};
                 PRAGMA user_version = {SCHEMA_VERSION};"
            ))
            .map_err(|e| self.err(e))?;
        self.check_schema()
    }

    /// Stores templates of one eye, of images used as they are ([`Gallery::enroll_from`] with no provenance).
    pub fn enroll(
        &mut self,
        subject: &str,
        eye: Eye,
        templates: &[(String, Template)],
        policy: EnrolPolicy,
    ) -> Result<Vec<i64>> {
        self.enroll_from(subject, eye, templates, policy, &Provenance::default())
    }

    /// Stores templates of one eye, made from frames of `provenance`'s camera and decoding, in one transaction:
    /// all of them or, on any failure, none. An eye enrolled already is refused, appended to or replaced as
    /// `policy` says; a template equal to another of the same enrolment (the same image twice) is refused.
    /// Concurrent enrolments serialise: the check and the insert are one write transaction, so the second
    /// enrolment of an eye sees the first.
    pub fn enroll_from(
        &mut self,
        subject: &str,
        eye: Eye,
        templates: &[(String, Template)],
        policy: EnrolPolicy,
        provenance: &Provenance,
    ) -> Result<Vec<i64>> {
        check_subject(subject)?;
        let blobs: Vec<Vec<u8>> = templates.iter().map(|(_, t)| t.to_bytes()).collect();
        for (i, b) in blobs.iter().enumerate() {
            if let Some(j) = blobs[..i].iter().position(|x| x == b) {
                return Err(GalleryError::Duplicate {
                    image: templates[i].0.clone(),
                    other: templates[j].0.clone(),
                });
            }
        }
        let path = self.path.clone();
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| classify(&path, e))?;
        let existing: Vec<(String, Vec<u8>)> = {
            let mut stmt = tx
                // For the duplicate check: the identity's templates, never a blob larger than a template.
                .prepare(
                    "SELECT source, CASE WHEN length(template) <= ?3 THEN template ELSE x'' END
                     FROM templates WHERE subject = ?1 AND eye = ?2",
                )
                .map_err(|e| classify(&path, e))?;
            let rows = stmt
                .query_map(params![subject, eye.as_str(), MAX_TEMPLATE_BYTES], |r| {
                    Ok((r.get(0)?, r.get(1)?))
                })
                .and_then(|rows| rows.collect::<rusqlite::Result<Vec<_>>>())
                .map_err(|e| classify(&path, e))?;
            rows
        };
        // One gallery, one kind of code: a template of other settings would make every 1:N search fail. The
        // templates a replacement removes do not count.
        let replacing = policy == EnrolPolicy::Replace;
        let stored: Option<String> = tx
            .query_row(
                "SELECT encoder FROM templates WHERE NOT (?3 AND subject = ?1 AND eye = ?2) LIMIT 1",
                params![subject, eye.as_str(), replacing],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| classify(&path, e))?;
        if let (Some(stored), Some((_, t))) = (stored, templates.first()) {
            if stored != t.encoder {
                return Err(GalleryError::Invalid {
                    field: "settings",
                    reason: format!(
                        "the gallery holds codes made with {stored}; these are made with {} (enrol with the \
                         gallery's settings, or into another gallery)",
                        t.encoder
                    ),
                });
            }
        }
        match policy {
            EnrolPolicy::New if !existing.is_empty() => {
                return Err(GalleryError::Exists {
                    subject: subject.to_string(),
                    eye,
                })
            }
            EnrolPolicy::Append => {
                for ((source, _), b) in templates.iter().zip(&blobs) {
                    if let Some((other, _)) = existing.iter().find(|(_, x)| x == b) {
                        return Err(GalleryError::Duplicate {
                            image: source.clone(),
                            other: other.clone(),
                        });
                    }
                }
            }
            EnrolPolicy::Replace => {
                tx.execute(
                    "DELETE FROM templates WHERE subject = ?1 AND eye = ?2",
                    params![subject, eye.as_str()],
                )
                .map_err(|e| classify(&path, e))?;
            }
            EnrolPolicy::New => {}
        }
        let mut ids = Vec::with_capacity(templates.len());
        for ((source, t), blob) in templates.iter().zip(&blobs) {
            tx.execute(
                "INSERT INTO templates (subject, eye, source, encoder, template, optics, decoding)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    subject,
                    eye.as_str(),
                    source,
                    t.encoder,
                    blob,
                    provenance.optics,
                    provenance.decoding
                ],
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
        policy: EnrolPolicy,
    ) -> Result<Vec<i64>> {
        self.enroll_images_with(
            subject,
            eye,
            pipeline,
            images,
            policy,
            &|p| Ok(GreyImage::open(p)?),
            &Provenance::default(),
        )
    }

    /// [`Gallery::enroll_images`] with the images read by `load` (a camera's frames decoded, say), recorded as of
    /// `provenance`.
    #[allow(clippy::too_many_arguments)]
    pub fn enroll_images_with(
        &mut self,
        subject: &str,
        eye: Eye,
        pipeline: &Pipeline,
        images: &[PathBuf],
        policy: EnrolPolicy,
        load: &(dyn Fn(&Path) -> std::result::Result<GreyImage, wfiris_iris::IrisError> + Sync),
        provenance: &Provenance,
    ) -> Result<Vec<i64>> {
        use rayon::prelude::*;
        // What can be refused without the images, before the work of encoding them.
        check_subject(subject)?;
        let encoder = pipeline.descriptor();
        let templates = images
            .par_iter()
            .map(|p| {
                let img = load(p)?;
                let code = pipeline
                    .encode(&img)
                    .map_err(|e| e.with_origin(&p.display().to_string()))?
                    .code;
                let encoder = encoder.clone();
                Ok((p.display().to_string(), Template { encoder, code }))
            })
            .collect::<Result<Vec<_>>>()?;
        self.enroll_from(subject, eye, &templates, policy, provenance)
    }

    /// The SQL of the provenance columns: schema 1 has none.
    fn provenance_sql(&self) -> &'static str {
        if self.schema >= 2 {
            "optics, decoding"
        } else {
            "NULL, NULL"
        }
    }

    /// Every template, or those of one subject (and eye).
    pub fn templates(
        &self,
        subject: Option<&str>,
        eye: Option<Eye>,
    ) -> Result<Vec<StoredTemplate>> {
        let mut stmt = self
            .conn
            .prepare(&format!(
                // A blob larger than any template is not loaded: its size is reported instead.
                "SELECT id, subject, eye, source,
                        CASE WHEN typeof(template) = 'blob' AND length(template) <= ?3 THEN template END,
                        typeof(template), length(template), {}
                 FROM templates
                 WHERE (?1 IS NULL OR subject = ?1) AND (?2 IS NULL OR eye = ?2) ORDER BY id",
                self.provenance_sql()
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(
                params![subject, eye.map(Eye::as_str), MAX_TEMPLATE_BYTES],
                |r| {
                    Ok((
                        r.get::<_, i64>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                        r.get::<_, Option<Vec<u8>>>(4)?,
                        r.get::<_, String>(5)?,
                        r.get::<_, i64>(6)?,
                        Provenance::at(r, 7)?,
                    ))
                },
            )
            .map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for row in rows {
            let (id, subject, eye, source, blob, kind, len, provenance) =
                row.map_err(|e| self.err(e))?;
            let Some(blob) = blob else {
                return Err(GalleryError::BadTemplate {
                    path: self.path.clone(),
                    row: id,
                    reason: format!(
                        "a {kind} of {len} bytes, not a template (at most {MAX_TEMPLATE_BYTES} bytes)"
                    ),
                });
            };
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
                provenance,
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
        let mut out = rows
            .map(|row| {
                let (subject, eye, templates, enrolled_at) = row.map_err(|e| self.err(e))?;
                Ok(EnrolmentSummary {
                    subject,
                    eye: Eye::parse(&eye)?,
                    templates,
                    enrolled_at,
                    captured_by: Vec::new(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT DISTINCT subject, eye, {} FROM templates ORDER BY subject, eye",
                self.provenance_sql()
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    Provenance::at(r, 2)?,
                ))
            })
            .map_err(|e| self.err(e))?;
        for row in rows {
            let (subject, eye, provenance) = row.map_err(|e| self.err(e))?;
            let eye = Eye::parse(&eye)?;
            if let Some(s) = out
                .iter_mut()
                .find(|s| s.subject == subject && s.eye == eye)
            {
                let d = provenance.describe();
                if !s.captured_by.contains(&d) {
                    s.captured_by.push(d);
                }
            }
        }
        Ok(out)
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

/// A gallery path must be a regular file (or, to create one, not exist yet).
fn check_file(path: &Path, must_exist: bool) -> Result<()> {
    let not = |reason: &str| {
        Err(GalleryError::NotAGallery {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        })
    };
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) if m.is_dir() => not("a folder, not a gallery file"),
        Ok(_) => not("not a regular file"),
        Err(_) if must_exist => not("no such gallery"),
        Err(_) => Ok(()),
    }
}

/// Whether the file and its folder can be written by this process (as far as their modes tell).
fn writable(path: &Path) -> bool {
    let w = |p: &Path| std::fs::metadata(p).is_ok_and(|m| !m.permissions().readonly());
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    w(path) && w(dir) && {
        let probe = dir.join(format!(".wfiris-gallery-probe-{}", std::process::id()));
        let ok = std::fs::File::create(&probe).is_ok();
        let _ = std::fs::remove_file(&probe);
        ok
    }
}

/// A path in an SQLite URI: `?`, `#` and `%` percent-encoded.
fn uri_path(path: &Path) -> String {
    let text = path.display().to_string();
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '?' => out.push_str("%3f"),
            '#' => out.push_str("%23"),
            '%' => out.push_str("%25"),
            c => out.push(c),
        }
    }
    out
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
    // A value of the wrong type or encoding where the schema says otherwise: another program wrote to the file.
    let damaged_value = match &e {
        rusqlite::Error::InvalidColumnType(_, name, ty) => {
            Some(format!("column {name} holds a {ty} value"))
        }
        rusqlite::Error::FromSqlConversionFailure(i, ty, _) => {
            Some(format!("column {i} holds a {ty} value that cannot be read"))
        }
        rusqlite::Error::Utf8Error(_) => Some("text that is not UTF-8".to_string()),
        _ => None,
    };
    if let Some(reason) = damaged_value {
        return GalleryError::Damaged { path, reason };
    }
    match e.sqlite_error_code() {
        Some(ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked) => GalleryError::Locked(path),
        Some(ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt) => GalleryError::Damaged {
            path,
            reason: e.to_string(),
        },
        Some(ErrorCode::ReadOnly) => GalleryError::Database {
            path,
            reason: "the gallery cannot be written (a read-only file or folder)".into(),
        },
        Some(ErrorCode::CannotOpen) => GalleryError::Database {
            path,
            reason: "cannot be opened (a missing folder, or no permission)".into(),
        },
        _ => GalleryError::Database {
            path,
            reason: e.to_string(),
        },
    }
}
