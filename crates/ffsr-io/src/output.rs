//! Writing results: files replaced atomically, output folders swapped in whole, stdout
//! written with its errors reported, and JSON helpers.
//!
//! # Files
//! [`write_atomic`] writes into an unpredictable temporary file created exclusively beside the
//! target (`tempfile`: `.ffsr-XXXXXX.tmp.EXT`, short whatever the target's name) and renames it
//! over the target, so a failure never leaves a half-written file. A target that exists and is
//! not a regular file (a device such as `/dev/null`, a FIFO, a folder, a symbolic link) is
//! refused, never replaced.
//!
//! # Output sets
//! A command that writes a folder (`plan`, `demo`, `surface`, `no-qsm-region`) builds it as an
//! [`OutputSet`]: a fresh temporary folder beside the target, swapped in by
//! [`OutputSet::commit`] only when everything was written. A failure leaves the previous
//! output untouched; a success leaves exactly this run's files. An existing target is replaced
//! only if it is empty or an earlier ffsr output (it holds the marker file [`MARKER`]); any
//! other folder is refused, so `--out ~` cannot delete a home folder.
//!
//! # Interruption
//! [`install_interrupt_cleanup`] removes every temporary file and folder still pending when
//! SIGINT, SIGTERM or SIGHUP arrives, then exits with 130. Every file or folder this module
//! creates (temporary files, output sets, the folders inside them, the renames that publish
//! them) is created while holding the lock of the pending list, and nothing is created inside
//! a temporary the cleanup removed: otherwise a thread still running during the cleanup (a
//! `create_dir_all` of a subfolder) would recreate the removed temporary folder and leave it
//! behind. An interrupt that arrives after an output set was swapped in leaves the complete
//! new output (the swap is atomic), never a mix.

use anyhow::{Context, Result, anyhow, bail};
use ffsr::planner::LimitViolation;
use ffsr::{Pose, State};
use serde_json::{Value, json};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Marker file in every output folder ffsr writes; only folders holding it (or empty ones) are
/// replaced by a later run.
pub const MARKER: &str = ".ffsr-output";

/// The temporaries of this process, guarded by one lock that every creation of a file or
/// folder by this module holds.
struct Pending {
    /// Temporary files and folders to remove if the process is interrupted.
    paths: Vec<PathBuf>,
    /// Temporaries the interrupt cleanup removed: nothing is created in them again.
    removed: Vec<PathBuf>,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending { paths: Vec::new(), removed: Vec::new() });

fn pending() -> MutexGuard<'static, Pending> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// The lock, to create `path` (a file or folder, with its missing parents) while holding it;
/// errors if `path` lies in a temporary that the interrupt cleanup removed.
fn creating(path: &Path) -> Result<MutexGuard<'static, Pending>> {
    let list = pending();
    if list.removed.iter().any(|r| path.starts_with(r)) {
        bail!("interrupted: {} is no longer written", path.display());
    }
    Ok(list)
}

impl Pending {
    fn forget(&mut self, path: &Path) {
        self.paths.retain(|p| p != path);
    }

    /// Removes the pending temporaries for which `which` holds and records them as removed.
    fn remove(&mut self, which: impl Fn(&Path) -> bool) {
        let (gone, kept) = std::mem::take(&mut self.paths).into_iter().partition(|p| which(p));
        self.paths = kept;
        for p in &gone {
            remove_any(p);
        }
        self.removed.extend(gone);
    }
}

fn remove_any(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(path);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

/// On SIGINT/SIGTERM/SIGHUP: remove the pending temporary files and folders, exit 130.
/// The handler runs on its own thread and takes the lock under which every file and folder
/// is created and renamed, so it never sees a half-done swap or a folder being filled; it keeps
/// the lock until the process ends, so the threads still running create nothing more.
pub fn install_interrupt_cleanup() {
    let _ = ctrlc::set_handler(|| {
        let mut list = pending();
        list.remove(|_| true);
        let _ = writeln!(std::io::stderr(), "error: interrupted; temporary files removed");
        std::process::exit(130);
    });
}

/// The folder of `path` (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Errors unless `path` is absent or a regular file (symbolic links are not followed: a link
/// would be replaced by a file, which is not what its owner meant).
pub fn check_file_target(path: &Path) -> Result<()> {
    if path.file_name().is_none() {
        bail!("{} is not a file name", path.display());
    }
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => bail!(
            "{} exists and is not a regular file ({}); refusing to replace it",
            path.display(),
            kind(&m)
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(anyhow!("cannot inspect {}: {e}", path.display())),
    }
}

fn kind(m: &std::fs::Metadata) -> &'static str {
    let t = m.file_type();
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// A temporary file beside a target, removed on drop and on interruption.
struct TempFile {
    file: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl TempFile {
    fn beside(target: &Path) -> Result<TempFile> {
        let dir = parent_dir(target);
        let mut list = creating(target)?;
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
        // The target's extension, if short, so encoders that go by it (PNG) still work;
        // the name stays short whatever the target's length.
        let suffix = match target.extension().and_then(|e| e.to_str()) {
            Some(e) if e.len() <= 8 => format!(".tmp.{e}"),
            _ => ".tmp".to_string(),
        };
        let mut b = tempfile::Builder::new();
        b.prefix(".ffsr-").suffix(&suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // Like any new file: 0666 less the umask (tempfile's default is 0600).
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = b
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
        let path = file.path().to_path_buf();
        list.paths.push(path.clone());
        Ok(TempFile { file: Some(file), path })
    }

    /// Renames the temporary file over `target`.
    fn persist(mut self, target: &Path) -> Result<()> {
        // The temporary lies beside the target: neither was removed by an interrupt.
        let mut list = creating(&self.path)?;
        let file = self.file.take().expect("persisted once");
        // Checked again right before the rename: the target may have changed meanwhile.
        let done = match check_file_target(target) {
            Ok(()) => file
                .persist(target)
                .map(drop)
                .map_err(|e| anyhow!("cannot write {}: {}", target.display(), e.error)),
            Err(e) => Err(e),
        };
        list.forget(&self.path);
        done
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            let mut list = pending();
            drop(f);
            list.forget(&self.path);
        }
    }
}

/// Writes `bytes` to `path` atomically (see the module docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |f| f.write_all(bytes))
}

/// Like [`write_atomic`], with the content streamed by `write` into a buffered writer.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    check_file_target(path)?;
    let mut tmp = TempFile::beside(path)?;
    {
        let file = tmp.file.as_mut().expect("open").as_file_mut();
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)
            .and_then(|_| w.flush())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.persist(path)
}

/// Pretty JSON text of a value, with a trailing newline. serde_json prints f64 in the
/// shortest form that round-trips.
pub fn json_text(value: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON values serialise");
    s.push('\n');
    s
}

/// Writes `text` to stdout. A reader that went away (`| head`) ends the output quietly; any
/// other failure (`> /dev/full`) is an error, so the command exits with 2.
pub fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(anyhow!("cannot write to standard output: {e}"))
        }
        _ => Ok(()),
    }
}

/// Creates a folder (and parents).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    let _list = creating(dir)?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))
}

/// An output folder under construction (see the module docs): write into [`OutputSet::path`],
/// then [`OutputSet::commit`]. Dropped without a commit, the temporary folder is removed and
/// the target is untouched.
pub struct OutputSet {
    target: PathBuf,
    dir: Option<tempfile::TempDir>,
    path: PathBuf,
}

/// Errors unless `target` may be replaced by an output set: absent, or a real folder that is
/// empty or holds [`MARKER`].
fn check_dir_target(target: &Path, flag: &str) -> Result<()> {
    let m = match std::fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => bail!("{flag} {}: cannot inspect it: {e}", target.display()),
    };
    if !m.file_type().is_dir() {
        bail!("{flag} {} exists and is {}, not a folder", target.display(), kind(&m));
    }
    if target.join(MARKER).is_file() {
        return Ok(());
    }
    let mut entries = std::fs::read_dir(target)
        .with_context(|| format!("{flag} {}: cannot read the folder", target.display()))?;
    if entries.next().is_some() {
        bail!(
            "{flag} {} is a folder with files not written by ffsr (no {MARKER} marker); \
             refusing to replace it: give a new or empty folder",
            target.display()
        );
    }
    Ok(())
}

impl OutputSet {
    /// Starts an output set for `target`; `flag` names the option in messages (`--out`).
    /// Checks up front that the target may be replaced, so no work is wasted.
    pub fn new(target: &Path, flag: &str) -> Result<OutputSet> {
        if target.file_name().is_none() {
            bail!("{flag} {} does not name a folder", target.display());
        }
        check_dir_target(target, flag)?;
        let parent = parent_dir(target);
        let mut list = creating(target)?;
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create folder {}", parent.display()))?;
        let mut b = tempfile::Builder::new();
        b.prefix(".ffsr-");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // An ordinary folder: 0777 less the umask (tempfile's default is 0700).
            b.permissions(std::fs::Permissions::from_mode(0o777));
        }
        let dir = b
            .tempdir_in(parent)
            .with_context(|| format!("cannot create a temporary folder in {}", parent.display()))?;
        let path = dir.path().to_path_buf();
        list.paths.push(path.clone());
        let marked =
            std::fs::write(path.join(MARKER), "written by ffsr; replaced whole by its next run\n")
                .with_context(|| format!("cannot write in {}", path.display()));
        drop(list);
        let set = OutputSet { target: target.to_path_buf(), dir: Some(dir), path };
        marked.map(|()| set)
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The final path (under the target) of a path written under [`OutputSet::path`].
    pub fn final_path(&self, written: &Path) -> PathBuf {
        match written.strip_prefix(&self.path) {
            Ok(rel) => self.target.join(rel),
            Err(_) => written.to_path_buf(),
        }
    }

    /// Swaps the finished folder in place of the target (atomically where the system can
    /// exchange two paths) and removes the previous output. All of it holds the lock of the
    /// interrupt cleanup, which thus finds either the temporary folder or the previous output
    /// (under a temporary name) and removes it whole.
    pub fn commit(mut self) -> Result<()> {
        let mut list = creating(&self.path)?;
        if let Err(e) = check_dir_target(&self.target, "output folder") {
            // Unlocked before `self` drops, which removes the temporary folder under the lock.
            drop(list);
            return Err(e);
        }
        let new = self.dir.take().expect("committed once").keep();
        let swapped = swap_in(&new, &self.target);
        list.forget(&new);
        match swapped {
            Ok(old) => {
                if let Some(old) = old {
                    let _ = std::fs::remove_dir_all(&old);
                }
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_dir_all(&new);
                Err(e)
            }
        }
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if let Some(dir) = self.dir.take() {
            let mut list = pending();
            drop(dir);
            list.forget(&self.path);
        }
    }
}

/// Moves `new` to `target`; returns where the previous target now is (to be removed).
fn swap_in(new: &Path, target: &Path) -> Result<Option<PathBuf>> {
    let err = |e: std::io::Error| anyhow!("cannot move the output into {}: {e}", target.display());
    if std::fs::symlink_metadata(target).is_err() {
        std::fs::rename(new, target).map_err(err)?;
        return Ok(None);
    }
    #[cfg(target_os = "linux")]
    {
        use std::ffi::CString;
        use std::os::unix::ffi::OsStrExt;
        let a = CString::new(new.as_os_str().as_bytes()).map_err(|e| anyhow!("{e}"))?;
        let b = CString::new(target.as_os_str().as_bytes()).map_err(|e| anyhow!("{e}"))?;
        // SAFETY: two valid NUL-terminated paths; renameat2 only reads them.
        let rc = unsafe {
            libc::renameat2(
                libc::AT_FDCWD,
                a.as_ptr(),
                libc::AT_FDCWD,
                b.as_ptr(),
                libc::RENAME_EXCHANGE,
            )
        };
        if rc == 0 {
            return Ok(Some(new.to_path_buf()));
        }
        let e = std::io::Error::last_os_error();
        if !matches!(e.raw_os_error(), Some(libc::EINVAL) | Some(libc::ENOSYS)) {
            return Err(err(e));
        }
    }
    // No atomic exchange: move the old folder aside (over an empty placeholder), then the new
    // one in; put the old one back if the second rename fails.
    let parent = parent_dir(target);
    let aside = tempfile::Builder::new().prefix(".ffsr-old-").tempdir_in(parent).map_err(err)?;
    let aside = aside.keep();
    if let Err(e) = std::fs::rename(target, &aside) {
        let _ = std::fs::remove_dir(&aside);
        return Err(err(e));
    }
    if let Err(e) = std::fs::rename(new, target) {
        let _ = std::fs::rename(&aside, target);
        return Err(err(e));
    }
    Ok(Some(aside))
}

/// Angles in radians as a list of degrees (JSON fields `…_deg`).
pub fn degrees(v: &[f64]) -> Vec<f64> {
    v.iter().map(|a| a.to_degrees()).collect()
}

/// `{attitude_deg, x, y}` of a pose.
pub fn pose_json(p: &Pose) -> Value {
    json!({ "attitude_deg": p.attitude.to_degrees(), "x": p.x, "y": p.y })
}

/// `{base_attitude_deg, joints_deg}` of a state.
pub fn state_json(s: &State) -> Value {
    json!({ "base_attitude_deg": s.base_attitude.to_degrees(), "joints_deg": degrees(&s.joints) })
}

/// A limit violation of a plan's records (planar or spatial) as its summary lists it: angles in
/// degrees (the limit's unit), joints and reconfigurations counted from 1.
pub fn violation_json(v: &LimitViolation) -> Value {
    let show = |x: f64| if v.limit.is_angular() { x.to_degrees() } else { x };
    json!({
        "limit": v.limit.name(),
        "unit": v.limit.unit(),
        "bound": show(v.bound),
        "worst": show(v.worst),
        "t": v.t,
        "tau": v.tau,
        "joint": v.joint.map(|j| j + 1),
        "phase": v.phase.name(),
        "reconfiguration": v.reconfiguration.map(|i| i + 1),
        "samples": v.samples,
        "text": v.to_string(),
    })
}

/// Errors if any of `values` is not finite: numbers that overflowed must not reach the output
/// (serde_json would print them as `null`).
pub fn ensure_finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<()> {
    if values.into_iter().any(|v| !v.is_finite()) {
        bail!("{what} is not a finite number for this input (the values overflow f64)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_a_file_and_leaves_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.txt");
        write_atomic(&f, b"one").unwrap();
        write_atomic(&f, b"two").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn non_regular_targets_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_atomic(dir.path(), b"x").unwrap_err();
        assert!(format!("{e:#}").contains("not a regular file"), "{e:#}");
        let e = write_atomic(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(format!("{e:#}").contains("a device"), "{e:#}");
        #[cfg(unix)]
        {
            let link = dir.path().join("link");
            std::os::unix::fs::symlink(dir.path().join("elsewhere"), &link).unwrap();
            let e = write_atomic(&link, b"x").unwrap_err();
            assert!(format!("{e:#}").contains("symbolic link"), "{e:#}");
            assert!(!dir.path().join("elsewhere").exists());
        }
    }

    #[test]
    fn long_names_do_not_overflow_through_the_temporary_name() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("n".repeat(255));
        write_atomic(&f, b"ok").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"ok");
    }

    #[test]
    fn output_set_replaces_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let set = OutputSet::new(&out, "--out").unwrap();
        std::fs::write(set.path().join("a"), "1").unwrap();
        std::fs::write(set.path().join("b"), "1").unwrap();
        set.commit().unwrap();
        // A failed second run (dropped before the commit) leaves the first untouched.
        let set = OutputSet::new(&out, "--out").unwrap();
        std::fs::write(set.path().join("c"), "2").unwrap();
        drop(set);
        let names = |p: &Path| {
            let mut v: Vec<String> = std::fs::read_dir(p)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert_eq!(names(&out), [MARKER, "a", "b"]);
        // A successful run leaves exactly its own files.
        let set = OutputSet::new(&out, "--out").unwrap();
        std::fs::write(set.path().join("c"), "3").unwrap();
        set.commit().unwrap();
        assert_eq!(names(&out), [MARKER, "c"]);
        assert_eq!(names(dir.path()), ["out"], "no temporary folder left");
        // A folder of someone else's files is refused before any work.
        let foreign = dir.path().join("home");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
        let e = OutputSet::new(&foreign, "--out").err().unwrap();
        assert!(format!("{e:#}").contains("not written by ffsr"), "{e:#}");
        let e = OutputSet::new(&foreign.join("notes.txt"), "--out").err().unwrap();
        assert!(format!("{e:#}").contains("not a folder"), "{e:#}");
    }

    #[test]
    fn nothing_is_created_in_a_temporary_the_interrupt_removed() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let set = OutputSet::new(&out, "--out").unwrap();
        std::fs::write(set.path().join("a"), "1").unwrap();
        // The handler's cleanup (of this test's temporaries only) holds the lock while a
        // writer tries to create a subfolder of the output set: the writer waits, then
        // refuses instead of recreating the removed folder.
        let mut list = pending();
        list.remove(|p| p.starts_with(dir.path()));
        assert!(!set.path().exists());
        let sub = set.path().join("sub");
        let writer = std::thread::spawn(move || ensure_dir(&sub));
        std::thread::sleep(std::time::Duration::from_millis(50));
        assert!(!set.path().exists() && !writer.is_finished(), "the writer waits for the lock");
        drop(list);
        let e = writer.join().unwrap().unwrap_err();
        assert!(format!("{e:#}").contains("interrupted"), "{e:#}");
        assert!(write_atomic(&set.path().join("sub/b.csv"), b"x").is_err());
        assert!(set.commit().is_err());
        // A file interrupted while being written is not renamed into place.
        let file = dir.path().join("f.csv");
        let e = write_atomic_with(&file, |w| {
            pending().remove(|p| p.starts_with(dir.path()));
            w.write_all(b"x")
        })
        .unwrap_err();
        assert!(format!("{e:#}").contains("interrupted"), "{e:#}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing left");
    }
}
