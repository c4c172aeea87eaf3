//! Reading the files a user names: only regular files, and only up to a size, so that a pipe (which would block),
//! a device (`/dev/zero` never ends) or a huge file is refused before anything is read.

use std::io::Read;
use std::path::Path;

/// Largest settings file (camera, recognition, design) read, bytes.
pub const MAX_SETTINGS_FILE_BYTES: u64 = 16 << 20;

/// Reads the whole of `path`, a regular file (a link to one is followed) of at most `max_bytes`.
pub fn read_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other(if meta.is_dir() {
            "is a folder, not a file".to_string()
        } else {
            "not a regular file (a pipe or device is not read)".to_string()
        }));
    }
    let too_big = |n: u64| {
        std::io::Error::other(format!(
            "{} bytes, more than the {} a file may have here",
            n,
            crate::budget::format_bytes(max_bytes as f64)
        ))
    };
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    let mut out = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(max_bytes + 1)
        .read_to_end(&mut out)?;
    if out.len() as u64 > max_bytes {
        // It grew while being read.
        return Err(too_big(out.len() as u64));
    }
    Ok(out)
}

/// [`read_regular_file`] as UTF-8 text, within [`MAX_SETTINGS_FILE_BYTES`].
pub fn read_settings_file(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_regular_file(path, MAX_SETTINGS_FILE_BYTES)?)
        .map_err(|_| std::io::Error::other("not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipes_devices_folders_and_large_files_are_refused_unread() {
        let e = read_regular_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = read_regular_file(Path::new("/"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        let dir = std::env::temp_dir().join(format!("wfiris-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.toml");
        std::fs::write(&f, vec![b'x'; 2000]).unwrap();
        assert_eq!(read_regular_file(&f, 2000).unwrap().len(), 2000);
        let e = read_regular_file(&f, 1999).unwrap_err();
        assert!(e.to_string().contains("2000 bytes"), "{e}");
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(read_settings_file(&f)
            .unwrap_err()
            .to_string()
            .contains("UTF-8"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
