//! A full disk and a read-only folder during `forage train` (issue #38): the
//! error names the file that could not be written and says how to resume;
//! once the cause is removed, `--resume` ships the same bytes as a run that was
//! never disturbed. The disk is a small tmpfs, so the test needs root (mount);
//! where mounting is not allowed it says so and passes.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A tmpfs mounted at a fresh folder, unmounted when dropped (also on a panic).
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// Mount `size` (e.g. "28k") at `at`; None where this process may not mount.
    fn mount(at: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .output()
            .is_ok_and(|o| o.status.success());
        ok.then(|| Tmpfs(at.to_path_buf()))
    }

    /// Remount with `opts` (e.g. "ro" or "rw,size=16m").
    fn remount(&self, opts: &str) {
        let o = Command::new("mount")
            .args(["-o", &format!("remount,{opts}")])
            .arg(&self.0)
            .output()
            .unwrap();
        assert!(o.status.success(), "remount {opts}: {o:?}");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).output();
    }
}

/// A small training run into `out` (12 generations of 4 on 20-step episodes).
fn train(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_forage"))
        .args([
            "train",
            "--seed",
            "99",
            "--iterations",
            "12",
            "--sessions",
            "1",
        ])
        .args([
            "--episodes",
            "1",
            "--popsize",
            "4",
            "--steps",
            "20",
            "--hidden",
            "4",
        ])
        .args([
            "--validate-episodes",
            "2",
            "--final-episodes",
            "2",
            "--threads",
            "1",
        ])
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("forage runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The error a user sees: non-zero, no panic, the file named, inside the run.
fn assert_names_a_file_of(o: &Output, run: &Path, os_error: &str) {
    let e = stderr(o);
    assert!(!o.status.success(), "the run did not fail: {e}");
    assert!(!e.contains("panicked"), "a panic: {e}");
    assert!(
        e.contains(os_error),
        "not the expected cause ({os_error}): {e}"
    );
    let named = e.split_whitespace().any(|w| {
        w.trim_end_matches(':')
            .starts_with(&format!("{}/", run.display()))
    });
    assert!(named, "the message names no file of {}: {e}", run.display());
    assert!(
        e.contains(&format!("forage train --resume --out {}", run.display())),
        "the message does not say how to resume: {e}"
    );
}

#[test]
fn a_full_disk_and_a_read_only_folder_name_the_file_and_resume_to_the_same_bytes() {
    let at = std::env::temp_dir().join(format!("forage-disk-{}", std::process::id()));
    let run = at.join("run");
    // The undisturbed run, at the same path, so only the disk differs.
    let Some(disk) = Tmpfs::mount(&at, "16m") else {
        eprintln!(
            "SKIPPED: cannot mount a tmpfs here (needs root) — the full-disk test did not run"
        );
        return;
    };
    let o = train(&run, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = std::fs::read(run.join("best.json")).unwrap();
    drop(disk);

    // The smallest disk, in pages, on which the run gets past its first
    // checkpoint and then fills it (28 kB on x86-64 Linux; searched, so
    // another page size or file size finds its own).
    let page: usize = Command::new("getconf")
        .arg("PAGESIZE")
        .output()
        .ok()
        .and_then(|o| String::from_utf8_lossy(&o.stdout).trim().parse().ok())
        .unwrap_or(4096);
    let (disk, o) = (2..64)
        .find_map(|pages| {
            let disk = Tmpfs::mount(&at, &format!("{}", pages * page)).unwrap();
            let o = train(&run, &[]);
            if !o.status.success() && run.join("checkpoint.json").is_file() {
                Some((disk, o))
            } else {
                None
            }
        })
        .expect("no disk size between 2 and 64 pages stops the run after a checkpoint");
    assert_names_a_file_of(&o, &run, "os error 28");

    // The folder read-only: resuming fails the same clear way.
    disk.remount("ro");
    let o = train(&run, &["--resume"]);
    assert_names_a_file_of(&o, &run, "os error 30");

    // The cause removed: the resumed run ships the undisturbed bytes.
    disk.remount("rw,size=16m");
    let o = train(&run, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(run.join("best.json")).unwrap() == want,
        "best.json after the full disk differs from the undisturbed run's"
    );
    drop(disk);
    let _ = std::fs::remove_dir_all(&at);
}

/// Every command that writes files, pointed at a read-only disk, fails with a
/// message naming the file or folder it could not write (and no panic).
#[test]
fn every_writing_command_names_what_it_could_not_write() {
    let at = std::env::temp_dir().join(format!("forage-ro-{}", std::process::id()));
    let Some(disk) = Tmpfs::mount(&at, "1m") else {
        eprintln!(
            "SKIPPED: cannot mount a tmpfs here (needs root) — the read-only test did not run"
        );
        return;
    };
    std::fs::create_dir_all(at.join("x")).unwrap();
    disk.remount("ro");
    let x = at.join("x");
    // Each command's flags, then the file or folder it writes (inside `x`).
    let writes: [(&[&str], &str); 10] = [
        (&["render", "--steps", "5", "--out"], "render"),
        (&["render", "--steps", "5", "--html"], "r.html"),
        (
            &["eval", "--episodes", "1", "--steps", "5", "--trace"],
            "traces",
        ),
        (
            &["eval", "--episodes", "1", "--steps", "5", "--episodes-csv"],
            "e.csv",
        ),
        (&["export", "--onnx"], "p.onnx"),
        (&["export", "--safetensors"], "p.safetensors"),
        (
            &[
                "sweep",
                "--param",
                "robots",
                "--policy",
                "policies/paper.json",
                "--episodes",
                "1",
                "--steps",
                "5",
                "--out",
            ],
            "sweep",
        ),
        (&["paper", "--episodes", "1", "--out"], "report"),
        (
            &["fuzzy", "plot", "--rules", "rules/paper.fll", "--out"],
            "fig1",
        ),
        (&["sim", "--out"], "sim"),
    ];
    let commands: Vec<Vec<String>> = writes
        .iter()
        .map(|&(flags, file)| {
            let mut a: Vec<String> = flags.iter().map(|f| f.to_string()).collect();
            a.push(x.join(file).display().to_string());
            a
        })
        .collect();
    for args in &commands {
        let o = Command::new(env!("CARGO_BIN_EXE_forage"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("forage runs");
        let e = stderr(&o);
        assert!(
            !o.status.success(),
            "forage {args:?} wrote to a read-only disk"
        );
        assert!(!e.contains("panicked"), "forage {args:?}: a panic: {e}");
        assert!(
            e.contains(&format!("{}/", x.display())) && e.contains("os error 30"),
            "forage {args:?}: the message names no file or folder it could not write: {e}"
        );
    }
    drop(disk);
    let _ = std::fs::remove_dir_all(&at);
}
