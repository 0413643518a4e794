//! What the oracle tests (`oracle_csg.rs`, `oracle_png.rs`) share: messages that pass libtest's
//! capture, the oracle binary, exits, running a model as OpenSCAD's tests run it (from its own
//! folder, with a timeout), and feeding a file list to a cache generator script.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// Prints a line that `cargo test` shows even for a passing test: libtest captures `println!`
/// and `eprintln!`, not direct writes to stderr.
pub fn say(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// Whether the environment variable `name` is set to `value`.
pub fn env_is(name: &str, value: &str) -> bool {
    std::env::var(name).as_deref() == Ok(value)
}

/// The oracle binary: `$OPENSCAD`, else `openscad`.
pub fn oracle_program() -> String {
    std::env::var("OPENSCAD").unwrap_or_else(|_| "openscad".into())
}

/// How a run ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Exit {
    /// The exit code; death by signal N is 128 + N, as the shell reports it.
    Code(i32),
    /// The run took longer than its timeout (seconds) and was killed.
    Timeout(u64),
}

impl std::fmt::Display for Exit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Exit::Code(c) => write!(f, "{c}"),
            Exit::Timeout(s) => write!(f, "timeout ({s}s)"),
        }
    }
}

/// The [`Exit`] of a finished process.
pub fn exit_of(st: ExitStatus) -> Exit {
    if let Some(c) = st.code() {
        return Exit::Code(c);
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(s) = st.signal() {
            return Exit::Code(128 + s);
        }
    }
    Exit::Code(-1)
}

/// Runs `program -o OUT ARGS... BASENAME` in the model's folder (so relative `include`/`use`
/// resolve, and messages name files as OpenSCAD's own tests see them), with `LC_ALL=C.UTF-8`,
/// no `OPENSCADPATH`, stdin from `/dev/null` and stdout and stderr to `OUT.stdout` /
/// `OUT.stderr`; `setup` may add to the command (an X display). Kills it after `timeout`.
pub fn run_model(
    program: &Path,
    args: &[String],
    model: &Path,
    out: &Path,
    timeout: Duration,
    setup: impl FnOnce(&mut Command),
) -> Exit {
    let log = |ext: &str| {
        let mut p = out.as_os_str().to_owned();
        p.push(ext);
        File::create(PathBuf::from(p)).expect("create log file")
    };
    let mut cmd = Command::new(program);
    cmd.arg("-o")
        .arg(out)
        .args(args)
        .arg(model.file_name().unwrap())
        .current_dir(model.parent().unwrap())
        .env_remove("OPENSCADPATH")
        .env("LC_ALL", "C.UTF-8")
        .stdin(Stdio::null())
        .stdout(log(".stdout"))
        .stderr(log(".stderr"));
    setup(&mut cmd);
    let mut child = cmd
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", program.display()));
    let deadline = Instant::now() + timeout;
    // Most runs take a few milliseconds: poll often (a `waitpid` each time costs nothing).
    let mut nap = Duration::from_micros(200);
    loop {
        if let Some(st) = child.try_wait().expect("wait") {
            return exit_of(st);
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Exit::Timeout(timeout.as_secs());
        }
        std::thread::sleep(nap);
        nap = (nap * 2).min(Duration::from_millis(5));
    }
}

/// Runs a cache generator script (`bash SCRIPT --cache CACHE --corpus CORPUS --openscad
/// ORACLE -j JOBS EXTRA... --list -`) with `files` on its stdin, one a line; its stderr
/// (progress, errors) goes straight to ours.
pub fn run_generator(
    script: &Path,
    corpus: &Path,
    cache: &Path,
    jobs: usize,
    extra: &[String],
    files: &[String],
) -> Output {
    let mut child = Command::new("bash")
        .arg(script)
        .arg("--cache")
        .arg(cache)
        .arg("--corpus")
        .arg(corpus)
        .arg("--openscad")
        .arg(oracle_program())
        .args(["-j", &jobs.to_string()])
        .args(extra)
        .args(["--list", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("run bash {}: {e}", script.display()));
    let mut list = files.join("\n");
    list.push('\n');
    child
        .stdin
        .take()
        .unwrap()
        .write_all(list.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}
