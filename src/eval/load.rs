//! Loading a model: the main file and every file it includes or uses, parsed up front.
//!
//! `include` and `use` paths are literal, so all files can be found before evaluation starts:
//! relative to the including file's folder first, then each folder of `OPENSCADPATH`. A file
//! that cannot be found gives OpenSCAD's warning and is skipped.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::diag::{Diagnostic, FileId, Severity, SourceMap};
use crate::syntax::{self, ast};

/// One loaded source file.
#[derive(Debug)]
pub struct LoadedFile {
    /// Its id in the source map.
    pub id: FileId,
    /// The canonical path.
    pub path: PathBuf,
    /// The name OpenSCAD prints in messages: the path relative to the main file's folder.
    pub display: String,
    /// The syntax tree.
    pub ast: ast::File,
}

/// The main file and everything it includes or uses.
#[derive(Debug, Default)]
pub struct Program {
    /// Every file's text, for diagnostics.
    pub sources: SourceMap,
    /// The files; index 0 is the main file.
    pub files: Vec<LoadedFile>,
    /// `(file index, path as written)` → index of the file it resolves to.
    pub resolved: HashMap<(usize, String), usize>,
    /// What the loading phase says, in OpenSCAD's wording and without a place (`WARNING: Can't
    /// open library ...`): the first lines of the evaluation's log.
    pub log: Vec<Diagnostic>,
    /// Warnings of the parser, as diagnostics.
    pub warnings: Vec<Diagnostic>,
    /// Where, in the main file's text, the command line's `-D` assignments begin (they are
    /// appended to it, as OpenSCAD appends them, and override without a warning).
    pub defines_at: Option<usize>,
    /// What the model sees: `$t` (`--animate`) and `$preview` (`false` with `--render`).
    pub specials: Specials,
    /// Font files registered by `use <file.ttf>` / `use <file.otf>` (canonical paths, each once,
    /// in the order first used), as OpenSCAD registers them with its font cache instead of
    /// reading them as models.
    pub fonts: Vec<PathBuf>,
}

/// The values of the special variables the command line sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Specials {
    /// `$t`, the animation time in `[0, 1)`.
    pub t: f64,
    /// `$preview`: `true` for a preview (the default), `false` for a render.
    pub preview: bool,
}

impl Default for Specials {
    fn default() -> Specials {
        Specials {
            t: 0.0,
            preview: true,
        }
    }
}

/// Why loading failed: the main file could not be read, or a file has a syntax error.
#[derive(Debug)]
pub enum LoadError {
    /// The main file could not be read.
    Io(String),
    /// A syntax error (with the warnings before it), and the sources to render it.
    Syntax(Vec<Diagnostic>, Box<SourceMap>),
}

/// Where `include`/`use` look after the including file's folder, as OpenSCAD does:
/// `OPENSCADPATH`, the user library folder, then the installed OpenSCAD's built-in libraries
/// (where MCAD lives), if any.
fn library_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("OPENSCADPATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default();
    if let Some(home) = std::env::var_os("HOME") {
        dirs.push(Path::new(&home).join(".local/share/OpenSCAD/libraries"));
    }
    for d in [
        "/usr/share/openscad/libraries",
        "/usr/local/share/openscad/libraries",
    ] {
        dirs.push(PathBuf::from(d));
    }
    dirs
}

/// Finds `written` relative to `dir`, then in `OPENSCADPATH`.
fn find(dir: &Path, written: &str) -> Option<PathBuf> {
    let candidates = std::iter::once(dir.to_path_buf()).chain(library_dirs());
    for base in candidates {
        let p = base.join(written);
        if p.is_file() {
            return Some(std::fs::canonicalize(&p).unwrap_or(p));
        }
    }
    None
}

/// `path` relative to `main_dir` (with `..` where needed), as OpenSCAD names files.
pub(crate) fn display_name(main_dir: &Path, path: &Path) -> String {
    let a: Vec<_> = main_dir.components().collect();
    let b: Vec<_> = path.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return path.to_string_lossy().into_owned();
    }
    let mut rel = PathBuf::new();
    for _ in common..a.len() {
        rel.push("..");
    }
    for c in &b[common..] {
        rel.push(c);
    }
    rel.to_string_lossy().into_owned()
}

/// Most include statements expanded (textually, as OpenSCAD does) when looking for include
/// warnings; beyond it the walk stops (a file including another twice at each of 20 levels
/// would expand a million times).
pub const MAX_INCLUDE_EXPANSIONS: usize = 100_000;

impl Program {
    /// Loads `path` and, recursively, every file it includes or uses.
    pub fn load(path: &Path) -> Result<Program, LoadError> {
        Program::load_with_defines(path, &[])
    }

    /// [`Program::load`] with the command line's `-D name=value` assignments appended to the
    /// main file, as OpenSCAD appends them (after an empty line and a line of its own, so that a
    /// syntax error in one is reported at the line OpenSCAD reports): they override the file's
    /// own assignments of those names, without the "was overwritten" warning.
    pub fn load_with_defines(path: &Path, defines: &[String]) -> Result<Program, LoadError> {
        let (mut text, _) = read_source(path)?;
        let at = (!defines.is_empty()).then(|| append_defines(&mut text, defines));
        let canon = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        let mut prog = Program::from_text(&canon, &path.display().to_string(), text)?;
        prog.defines_at = at;
        Ok(prog)
    }

    /// Loads a model given as text, as if it were the file `path` (which need not exist;
    /// includes resolve relative to its folder).
    pub fn from_text(path: &Path, display: &str, text: String) -> Result<Program, LoadError> {
        let mut prog = Program::default();
        let main_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let display = Path::new(display)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| display.to_string());
        prog.add(path.to_path_buf(), display, text)?;
        let mut next = 0;
        let mut uses_missing = Vec::new();
        while next < prog.files.len() {
            let dir = prog.files[next]
                .path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let mut refs = Vec::new();
            collect_paths(&prog.files[next].ast.stmts, &mut refs);
            for (written, is_use) in refs {
                if prog.resolved.contains_key(&(next, written.clone())) {
                    continue;
                }
                if is_use && is_font_path(&written) {
                    match find(&dir, &written) {
                        Some(p) if !prog.fonts.contains(&p) => prog.fonts.push(p),
                        Some(_) => {}
                        None => uses_missing.push(written),
                    }
                    continue;
                }
                match find(&dir, &written) {
                    Some(p) => {
                        let idx = match prog.files.iter().position(|f| f.path == p) {
                            Some(i) => i,
                            None => {
                                let bytes = std::fs::read(&p).unwrap_or_default();
                                let (text, _) = syntax::decode_source(&bytes);
                                let name = display_name(&main_dir, &p);
                                prog.add(p, name, text)?
                            }
                        };
                        prog.resolved.insert((next, written), idx);
                    }
                    None if is_use => uses_missing.push(written),
                    None => {}
                }
            }
            next += 1;
        }
        // Include warnings come from 2021.01's lexer, which expands includes in source order as
        // it reads them; missing libraries are reported after the parse.
        let mut stack = Vec::new();
        let mut expanded = 0;
        prog.include_warnings(0, &mut stack, &mut expanded);
        for written in uses_missing {
            let warning = format!("Can't open library '{written}'.");
            prog.log
                .push(Diagnostic::unlocated(Severity::Warning, warning));
            if is_font_path(&written) {
                let error = format!("Can't read font with path '{written}'");
                prog.log.push(Diagnostic::unlocated(Severity::Error, error));
            }
        }
        Ok(prog)
    }

    /// The files that some file `use`s, in the order they were loaded (each once).
    pub fn used_files(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for (file, f) in self.files.iter().enumerate() {
            let mut refs = Vec::new();
            collect_paths(&f.ast.stmts, &mut refs);
            for (written, is_use) in refs {
                if is_use
                    && let Some(&t) = self.resolved.get(&(file, written))
                    && !out.contains(&t)
                {
                    out.push(t);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// How open include files are told apart: by the file included (its canonical path). The
    /// main file is never on the list of open files, as in 2021.01. (2021.01 sometimes opens a
    /// file that is already open once more when it is written with `..` in its path, depending
    /// on the working directory; that is not reproduced.)
    fn included(&self, file: usize, written: &str) -> Option<usize> {
        self.resolved.get(&(file, written.to_string())).copied()
    }

    /// Walks file `file`'s includes in source order as 2021.01's lexer expands them, warning
    /// about each that cannot be opened: missing, or already being included (the main file does
    /// not count, so a file may include itself once).
    fn include_warnings(&mut self, file: usize, stack: &mut Vec<usize>, expanded: &mut usize) {
        let mut refs = Vec::new();
        collect_paths(&self.files[file].ast.stmts, &mut refs);
        for (written, is_use) in refs {
            if is_use {
                continue;
            }
            match self.included(file, &written) {
                Some(target) if !stack.contains(&target) => {
                    *expanded += 1;
                    if *expanded > MAX_INCLUDE_EXPANSIONS {
                        continue;
                    }
                    stack.push(target);
                    self.include_warnings(target, stack, expanded);
                    stack.pop();
                }
                _ => self.log.push(Diagnostic::unlocated(
                    Severity::Warning,
                    format!("Can't open include file '{written}'."),
                )),
            }
        }
    }

    fn add(&mut self, path: PathBuf, display: String, text: String) -> Result<usize, LoadError> {
        let id = self.sources.add(display.clone(), text);
        match syntax::parse(self.sources.text(id), id) {
            Ok(p) => {
                self.warnings.extend(p.warnings);
                self.files.push(LoadedFile {
                    id,
                    path,
                    display,
                    ast: p.ast,
                });
                Ok(self.files.len() - 1)
            }
            Err(d) => Err(LoadError::Syntax(
                d,
                Box::new(std::mem::take(&mut self.sources)),
            )),
        }
    }
}

/// Reads a model file and decodes it (see [`syntax::decode_source`]): its text, and whether it
/// was not valid UTF-8.
pub fn read_source(path: &Path) -> Result<(String, bool), LoadError> {
    let bytes = std::fs::read(path)
        .map_err(|e| LoadError::Io(format!("cannot read `{}`: {e}", path.display())))?;
    Ok(syntax::decode_source(&bytes))
}

/// Appends the command line's `-D` assignments to a main file's text as OpenSCAD 2021.01 does
/// (`text + "\n\x03\n" + "a=1;\n" + ...`, with an empty line standing in for its end-of-text
/// marker, so that the lines are numbered alike); returns where they begin.
pub fn append_defines(text: &mut String, defines: &[String]) -> usize {
    text.push_str("\n\n");
    let at = text.len();
    for d in defines {
        text.push_str(d);
        text.push_str(";\n");
    }
    at
}

/// Whether a `use`d path names a font file (`.ttf` or `.otf`, in any case), which OpenSCAD
/// registers as a font instead of reading it as a model (2021.01's `FileModule::registerUse`).
fn is_font_path(written: &str) -> bool {
    Path::new(written)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ttf") || e.eq_ignore_ascii_case("otf"))
}

/// Every `include`/`use` path written anywhere in `stmts`, in source order.
fn collect_paths(stmts: &[ast::Stmt], out: &mut Vec<(String, bool)>) {
    use ast::{InstanceKind, StmtKind};
    for s in stmts {
        match &s.kind {
            StmtKind::Include(p) => out.push((p.path.clone(), false)),
            StmtKind::Use(p) => out.push((p.path.clone(), true)),
            StmtKind::Block(b) => collect_paths(b, out),
            StmtKind::ModuleDef(m) => collect_paths(std::slice::from_ref(&m.body), out),
            StmtKind::Instance(i) => match &i.kind {
                InstanceKind::Call { child, .. } => collect_paths(std::slice::from_ref(child), out),
                InstanceKind::If {
                    then, otherwise, ..
                } => {
                    collect_paths(std::slice::from_ref(then), out);
                    if let Some(o) = otherwise {
                        collect_paths(std::slice::from_ref(o), out);
                    }
                }
            },
            _ => {}
        }
    }
}
