//! `--term` (src/output/term.rs): the half-block encoder's exact output, the other protocols'
//! framing, terminal detection from the environment, and the preview drawn in a real tmux
//! session.

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use base64::Engine;
use scadbeam::output::term::{Protocol, detect, half_blocks, iterm2, kitty, picture_size};
use scadbeam::render::Image;

fn img(w: u32, h: u32, px: &[[u8; 4]]) -> Image {
    Image {
        width: w,
        height: h,
        pixels: px.to_vec(),
    }
}

#[test]
fn half_blocks_of_a_tiny_image() {
    let (r, g, b, w) = (
        [255, 0, 0, 255],
        [0, 255, 0, 255],
        [0, 0, 255, 255],
        [255, 255, 255, 255],
    );
    // 2 × 3: rows (r g), (b b), (w, transparent). The last row pairs with the background.
    let i = img(2, 3, &[r, g, b, b, w, [9, 9, 9, 0]]);
    let out = half_blocks(&i, [10, 20, 30]);
    let expected = concat!(
        "\x1b[38;2;255;0;0m\x1b[48;2;0;0;255m▀",
        "\x1b[38;2;0;255;0m▀",
        "\x1b[0m\n",
        "\x1b[38;2;255;255;255m\x1b[48;2;10;20;30m▀",
        "\x1b[38;2;10;20;30m▀",
        "\x1b[0m\n",
    );
    assert_eq!(out, expected);
}

#[test]
fn half_blocks_composite_translucent_pixels() {
    let i = img(1, 2, &[[255, 255, 255, 128], [0, 0, 0, 0]]);
    let out = half_blocks(&i, [0, 0, 0]);
    assert_eq!(out, "\x1b[38;2;128;128;128m\x1b[48;2;0;0;0m▀\x1b[0m\n");
}

#[test]
fn kitty_frames_its_payload_in_chunks() {
    let png = vec![7u8; 10_000]; // 13,336 bytes of base64: 4 chunks
    let out = kitty(&png, 40);
    assert!(out.starts_with("\x1b_Ga=T,f=100,c=40,m=1;"));
    assert!(out.ends_with("\x1b\\\n"));
    let chunks: Vec<&str> = out
        .trim_end()
        .split("\x1b\\")
        .filter(|c| !c.is_empty())
        .collect();
    assert_eq!(chunks.len(), 4);
    assert!(chunks[1].starts_with("\x1b_Gm=1;") && chunks[3].starts_with("\x1b_Gm=0;"));
    let payload: String = chunks
        .iter()
        .map(|c| &c[c.find(';').unwrap() + 1..])
        .inspect(|p| assert!(p.len() <= 4096))
        .collect();
    let back = base64::engine::general_purpose::STANDARD
        .decode(payload)
        .unwrap();
    assert_eq!(back, png);
}

#[test]
fn iterm2_says_the_size_and_width() {
    let out = iterm2(b"abc", 12);
    assert_eq!(
        out,
        "\x1b]1337;File=inline=1;size=3;width=12;preserveAspectRatio=1:YWJj\x07\n"
    );
}

#[test]
fn sixel_is_a_dcs_sequence() {
    let i = img(2, 2, &[[255, 0, 0, 255]; 4]);
    let out = scadbeam::output::term::sixel(&i, [0, 0, 0]).unwrap();
    assert!(out.starts_with("\x1bP"), "{out:?}");
    assert!(out.trim_end().ends_with("\x1b\\"), "{out:?}");
}

#[test]
fn terminals_are_detected_from_the_environment() {
    let cases: &[(&[(&str, &str)], Protocol)] = &[
        (&[("TERM", "xterm-256color")], Protocol::HalfBlocks),
        (&[], Protocol::HalfBlocks),
        (&[("TERM", "xterm-kitty")], Protocol::Kitty),
        (
            &[("KITTY_WINDOW_ID", "1"), ("TERM", "xterm")],
            Protocol::Kitty,
        ),
        (&[("TERM_PROGRAM", "ghostty")], Protocol::Kitty),
        (&[("TERM_PROGRAM", "iTerm.app")], Protocol::Iterm2),
        (&[("LC_TERMINAL", "iTerm2")], Protocol::Iterm2),
        (&[("TERM_PROGRAM", "WezTerm")], Protocol::Iterm2),
        (&[("TERM", "foot")], Protocol::Sixel),
        (&[("TERM", "mlterm")], Protocol::Sixel),
        (&[("TERM", "xterm-sixel")], Protocol::Sixel),
        // tmux passes no graphics through: half-blocks, whatever runs outside it.
        (
            &[("TMUX", "/tmp/t,1,0"), ("TERM", "xterm-kitty")],
            Protocol::HalfBlocks,
        ),
        (
            &[("TERM", "tmux-256color"), ("TERM_PROGRAM", "iTerm.app")],
            Protocol::HalfBlocks,
        ),
        (&[("TERM", "screen")], Protocol::HalfBlocks),
    ];
    for (vars, want) in cases {
        let env: HashMap<&str, &str> = vars.iter().copied().collect();
        let got = detect(|k| env.get(k).map(|v| v.to_string()));
        assert_eq!(got, *want, "{vars:?}");
    }
    assert_eq!(Protocol::parse("auto"), Ok(None));
    assert_eq!(Protocol::parse("Kitty"), Ok(Some(Protocol::Kitty)));
    assert_eq!(Protocol::parse("blocks"), Ok(Some(Protocol::HalfBlocks)));
    assert!(Protocol::parse("vt100").is_err());
}

#[test]
fn pictures_fit_the_terminal() {
    // Half-blocks: a pixel a column, two a row, 4:3 at most, two rows left for the prompt.
    assert_eq!(picture_size(Protocol::HalfBlocks, 80, 24), (80, 44));
    assert_eq!(picture_size(Protocol::HalfBlocks, 40, 50), (40, 30));
    // Pixel protocols: 8 × 16 pixels a cell.
    assert_eq!(picture_size(Protocol::Kitty, 100, 60), (800, 600));
    assert_eq!(picture_size(Protocol::Sixel, 100, 20), (800, 288));
}

/// A private tmux server (its own socket), killed when dropped; `None` (after saying so) when
/// tmux cannot run, which fails instead with `SCADBEAM_REQUIRE_ORACLE=1`.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn start(name: &str) -> Option<Tmux> {
        let have = Command::new("tmux")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success());
        if !have {
            if common::oracle::env_is("SCADBEAM_REQUIRE_ORACLE", "1") {
                panic!("SCADBEAM_REQUIRE_ORACLE=1 but tmux cannot be run");
            }
            common::oracle::say("SKIPPED: tmux is not installed (the terminal preview tests)");
            return None;
        }
        Some(Tmux {
            socket: format!("scadbeam-{name}-{}", std::process::id()),
        })
    }

    fn run(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .output()
            .unwrap()
    }

    /// The pane's text (`-e`: with its colour escapes) once `done` says it is complete, or
    /// after 60 s.
    fn capture_until(&self, escapes: bool, done: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        let flags: &[&str] = if escapes { &["-p", "-e"] } else { &["-p"] };
        let mut pane = String::new();
        while start.elapsed() < Duration::from_secs(60) {
            let mut args = vec!["capture-pane"];
            args.extend_from_slice(flags);
            args.extend(["-t", "t"]);
            pane = String::from_utf8_lossy(&self.run(&args).stdout).into_owned();
            if done(&pane) {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        pane
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

/// The preview drawn by `scadbeam --term` inside a tmux session: the pane shows half-blocks in
/// the model's colours. Needs tmux; skipped without it, unless `SCADBEAM_REQUIRE_ORACLE=1`.
#[test]
fn the_preview_draws_in_tmux() {
    let Some(tmux) = Tmux::start("preview") else {
        return;
    };
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/csg.scad");
    let cmd = format!(
        "{} {} --term -q; sleep 30",
        env!("CARGO_BIN_EXE_scadbeam"),
        model.display()
    );
    let st = tmux.run(&["new-session", "-d", "-s", "t", "-x", "60", "-y", "24", &cmd]);
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let pane = tmux.capture_until(true, |p| p.matches('▀').count() > 500);
    let cells = pane.matches('▀').count();
    assert!(cells > 500, "the pane shows {cells} half-blocks:\n{pane}");
    // The scheme's background and the model's yellow (Cornfield's face colour, lit) are there,
    // as 24-bit colours.
    assert!(
        pane.contains("255;255;229"),
        "no background colour in the pane"
    );
    let yellow = pane
        .split("\x1b[")
        .filter_map(|e| e.strip_prefix("38;2;"))
        .filter_map(|c| {
            let v: Vec<u32> = c
                .split(['m', ';'])
                .take(3)
                .filter_map(|x| x.parse().ok())
                .collect();
            (v.len() == 3).then(|| (v[0], v[1], v[2]))
        })
        .any(|(r, g, b)| r > 150 && g > 120 && b < 80);
    assert!(yellow, "no model colour in the pane");
}

/// A render that takes more than half a second shows a progress bar on a terminal (a tmux
/// pane), and none when stderr is not a terminal.
#[test]
fn a_long_render_shows_a_progress_bar_only_on_a_terminal() {
    let Some(tmux) = Tmux::start("bar") else {
        return;
    };
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/csg.scad");
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let out = dir.join(format!("bar-{}.png", std::process::id()));
    let slow = ["--imgsize", "800,800", "--aa", "ss:6", "--threads", "1"];
    // Not a terminal: nothing but the picture.
    let o = Command::new(env!("CARGO_BIN_EXE_scadbeam"))
        .arg(&model)
        .arg("-o")
        .arg(&out)
        .args(slow)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("rendering"),
        "a progress bar on a pipe"
    );
    // A terminal: the bar.
    let cmd = format!(
        "{} {} -o {} {}; sleep 30",
        env!("CARGO_BIN_EXE_scadbeam"),
        model.display(),
        out.display(),
        slow.join(" ")
    );
    let st = tmux.run(&[
        "new-session",
        "-d",
        "-s",
        "t",
        "-x",
        "100",
        "-y",
        "10",
        &cmd,
    ]);
    assert!(st.status.success());
    let pane = tmux.capture_until(false, |p| p.contains("tiles"));
    assert!(
        pane.contains("tiles"),
        "no progress bar in the pane:\n{pane}"
    );
}
