//! The progress bar (indicatif) a long render shows on a terminal.

use std::io::IsTerminal;

use scadbeam::pipeline::{Ready, Render};
use scadbeam::render::camera::Camera;
use scadbeam::render::{Image, RenderSettings, RenderStats};

use super::args::Cli;

/// How long a render runs before the progress bar shows.
const BAR_AFTER: std::time::Duration = std::time::Duration::from_millis(500);

/// Renders, with a progress bar (indicatif) on stderr once the render has taken
/// [`BAR_AFTER`], if stderr is a terminal and `-q` is not given; nothing otherwise.
pub fn render_with_bar(
    cli: &Cli,
    ready: &mut Ready,
    camera: &Camera,
    settings: &RenderSettings,
) -> ((Image, RenderStats), Option<Image>) {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if cli.quiet || !std::io::stderr().is_terminal() {
        return ready.render_timed(camera, settings, Render::Plain);
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
    if let Ok(style) =
        ProgressStyle::with_template("rendering {bar:40} {pos}/{len} tiles, {elapsed}")
    {
        bar.set_style(style);
    }
    let start = std::time::Instant::now();
    let shown = std::sync::atomic::AtomicBool::new(false);
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        if start.elapsed() >= BAR_AFTER && !shown.swap(true, std::sync::atomic::Ordering::Relaxed) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    };
    let out = ready.render_timed(camera, settings, Render::Progress(&progress));
    bar.finish_and_clear();
    out
}
