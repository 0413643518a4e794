//! `--watch`: a run now, and again after every change to the files it read, until stopped.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::args::{Cli, check_usage};
use crate::{EXIT_USAGE, run, usage_error};

/// What wakes the watch loop.
enum Wake {
    /// Something changed in a watched folder.
    Changed(Vec<PathBuf>),
    /// Ctrl-C or SIGTERM.
    Stop,
}

/// `p`'s canonical path, or `p` if it has none (it does not exist).
fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Watches the folders of `files` not watched yet.
fn watch_dirs(files: &[PathBuf], dirs: &mut Vec<PathBuf>, w: &mut notify::RecommendedWatcher) {
    use notify::{RecursiveMode, Watcher};
    for d in files.iter().filter_map(|f| f.parent()) {
        if !dirs.iter().any(|x| x == d) && w.watch(d, RecursiveMode::NonRecursive).is_ok() {
            dirs.push(d.to_path_buf());
        }
    }
}

/// `--watch`: a run now, and again after every change to the files it read, until stopped.
pub fn run_watch(cli: &Cli) -> ExitCode {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::mpsc;
    use std::time::{Duration, Instant};
    if cli.animate.is_some() {
        return usage_error("--watch and --animate do not go together");
    }
    if let Err(e) = check_usage(cli) {
        return usage_error(e);
    }
    let (tx, rx) = mpsc::channel::<Wake>();
    let stop = tx.clone();
    let signals = AtomicUsize::new(0);
    // The first Ctrl-C stops after the run in progress (outputs are written whole or not at
    // all); a second one stops at once.
    if let Err(e) = ctrlc::set_handler(move || {
        if signals.fetch_add(1, Ordering::Relaxed) > 0 {
            std::process::exit(130);
        }
        let _ = stop.send(Wake::Stop);
    }) {
        return usage_error(format!("--watch cannot catch Ctrl-C: {e}"));
    }
    let mut watcher = match notify::recommended_watcher(move |ev: notify::Result<notify::Event>| {
        if let Ok(ev) = ev
            && !ev.kind.is_access()
        {
            let _ = tx.send(Wake::Changed(ev.paths));
        }
    }) {
        Ok(w) => w,
        Err(e) => return usage_error(format!("--watch cannot watch files: {e}")),
    };
    // Folders, not files: editors save by writing a new file over the old one. A file that
    // stops loading (a syntax error in an included file) stays watched, so fixing it counts.
    // The model's folder is watched before the first run, so a save during it is seen.
    let mut files = vec![canonical(&cli.model)];
    let mut dirs: Vec<PathBuf> = Vec::new();
    watch_dirs(&files, &mut dirs, &mut watcher);
    let what = cli
        .output
        .as_ref()
        .map_or("the preview".to_string(), |o| format!("`{}`", o.display()));
    let once = |files: &mut Vec<PathBuf>| {
        let start = Instant::now();
        let outcome = run(cli);
        let code = outcome.code;
        let secs = start.elapsed().as_secs_f64();
        if code == ExitCode::SUCCESS {
            if !cli.quiet {
                eprintln!(
                    "scadbeam: {what} done in {secs:.2} s; watching for changes (Ctrl-C stops)"
                );
            }
        } else if code == ExitCode::from(EXIT_USAGE) {
            eprintln!("scadbeam: the run failed; {what} is left as it was; watching for changes");
        } else {
            eprintln!(
                "scadbeam: the model has errors; {what} is left as it was; watching for changes"
            );
        }
        for f in outcome.files {
            if !files.contains(&f) {
                files.push(f);
            }
        }
    };
    once(&mut files);
    watch_dirs(&files, &mut dirs, &mut watcher);
    let is_ours = |paths: &[PathBuf], files: &[PathBuf]| {
        paths
            .iter()
            .any(|p| files.contains(p) || files.contains(&canonical(p)))
    };
    let debounce = Duration::from_millis(150);
    'watch: loop {
        match rx.recv() {
            Err(_) | Ok(Wake::Stop) => break,
            Ok(Wake::Changed(paths)) if is_ours(&paths, &files) => {
                // Debounce: an editor's save is several events; wait until ours stop.
                let mut until = Instant::now() + debounce;
                loop {
                    let left = until.saturating_duration_since(Instant::now());
                    match rx.recv_timeout(left) {
                        Ok(Wake::Stop) => break 'watch,
                        Ok(Wake::Changed(p)) if is_ours(&p, &files) => {
                            until = Instant::now() + debounce;
                        }
                        Ok(Wake::Changed(_)) => {}
                        Err(_) => break,
                    }
                }
                if cli.term.is_some() && std::io::stdout().is_terminal() {
                    print!("\x1b[2J\x1b[H");
                }
                once(&mut files);
                watch_dirs(&files, &mut dirs, &mut watcher);
            }
            Ok(Wake::Changed(_)) => {}
        }
    }
    if !cli.quiet {
        eprintln!("scadbeam: stopped watching");
    }
    ExitCode::SUCCESS
}
