//! DXF files as OpenSCAD 2021.01's `DxfData` reads them: the outlines of `import()` and the
//! extrusions' `file`, and the dimensions and crosses of `dxf_dim`/`dxf_cross`.
//!
//! The reader is OpenSCAD's own group-code loop (`dxfdata.cc`), not a general DXF parser: pairs
//! of lines (a group code, a value), with the values of codes 10–16, 20–26, 40–42, 50, 51 and 70
//! kept in shared slots whatever the entity, and the entity drawn when the next code 0 comes.
//! Its quirks are kept on purpose, because models depend on what 2021.01 made of their files:
//! INSERT reads its scale from codes 41/42 and its rotation from 50, ELLIPSE its axis ratio from
//! 40; coordinates in BLOCKS are neither moved by `origin` nor scaled; POLYLINE/VERTEX, SPLINE,
//! TEXT and the like are "unsupported" (a warning with their count); a value that is not a number
//! is an "Illegal value" warning and the rest of the file is still read. Endpoints are snapped
//! to a grid of 2^-10 (`GRID_COARSE`, with 2021.01's snapping to a neighbouring cell already in
//! use), and segments are chained into paths whose endpoints share a cell: open paths first,
//! then closed ones, each open path closed at the end.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use glam::DVec2;

use crate::eval::node::Fragments;

/// 2021.01's `GRID_COARSE`: 1/1024.
const GRID: f64 = 0.000_976_562_5;

/// What a DXF file gave.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DxfOutlines {
    /// Closed outlines (open paths closed), in model units: (v − origin) · scale.
    pub outlines: Vec<Vec<DVec2>>,
    /// OpenSCAD's warnings while reading (unsupported entities and the like), without the
    /// `WARNING: ` prefix.
    pub warnings: Vec<String>,
}

/// A DIMENSION entity as 2021.01 keeps it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dim {
    /// Code 70: the dimension type (low 3 bits) and flags (64: ordinate of x).
    pub kind: i32,
    /// Codes 10–16 / 20–26: definition points (10, 13, 14, 15 moved by `origin`; all scaled).
    pub coords: [[f64; 2]; 7],
    /// Code 50: the angle of rotated dimensions.
    pub angle: f64,
    /// Code 40 (scaled): the leader length.
    pub length: f64,
    /// Code 1: the dimension's text, which `dxf_dim(name=)` matches.
    pub name: String,
}

/// A chained path: indices into [`DxfData::points`]; a closed path repeats its first point's
/// position at the end.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DxfPath {
    /// The path's points, in order.
    pub indices: Vec<usize>,
    /// Whether the path came back to its start.
    pub closed: bool,
}

/// Everything 2021.01's `DxfData` constructor makes of a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DxfData {
    /// Every endpoint, snapped to the grid (also those of lines in blocks).
    pub points: Vec<DVec2>,
    /// Chained paths: the open ones first, then the closed ones.
    pub paths: Vec<DxfPath>,
    /// DIMENSION entities of the layer.
    pub dims: Vec<Dim>,
    /// Warnings, without the `WARNING: ` prefix.
    pub warnings: Vec<String>,
}

impl DxfData {
    /// The outlines as 2021.01's `toPolygon2d` gives them: each path backwards, the repeated
    /// point of closed paths dropped, open paths taken as closed.
    pub fn outlines(&self) -> Vec<Vec<DVec2>> {
        self.paths
            .iter()
            .map(|p| {
                let n = p.indices.len();
                let end = if p.closed { n } else { n + 1 };
                (1..end).map(|j| self.points[p.indices[n - j]]).collect()
            })
            .collect()
    }
}

/// Reads the outlines of `layer` (empty: every layer). `Err` with OpenSCAD's message when the
/// file cannot be read.
pub fn read_outlines(
    path: &Path,
    layer: &str,
    origin: DVec2,
    scale: f64,
    frag: &Fragments,
) -> Result<DxfOutlines, String> {
    let data = read(path, layer, origin, scale, frag)?;
    Ok(DxfOutlines {
        outlines: data.outlines(),
        warnings: data.warnings,
    })
}

/// Reads a file into 2021.01's `DxfData`. `Err("Can't open DXF file '…'.")` when it cannot be
/// opened (2021.01 then warns and goes on with nothing).
pub fn read(
    path: &Path,
    layer: &str,
    origin: DVec2,
    scale: f64,
    frag: &Fragments,
) -> Result<DxfData, String> {
    let bytes = std::fs::read(path)
        .map_err(|_| format!("Can't open DXF file '{}'.", path.to_string_lossy()))?;
    let text = String::from_utf8_lossy(&bytes);
    Ok(parse(&text, path, layer, origin, scale, frag))
}

/// The name 2021.01 gives the file in the "Unsupported DXF Entity" warning: relative to the
/// working folder (`boostfs_uncomplete`).
fn relative_name(path: &Path) -> String {
    let Ok(cwd) = std::env::current_dir() else {
        return path.to_string_lossy().into_owned();
    };
    if !path.is_absolute() {
        return path.to_string_lossy().into_owned();
    }
    let a: Vec<_> = path.components().collect();
    let b: Vec<_> = cwd.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = std::path::PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &a[common..] {
        out.push(c);
    }
    out.to_string_lossy().into_owned()
}

/// OpenSCAD's `QuotedString`: in double quotes, with `"` and `\` escaped.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
    out
}

/// 2021.01's `Grid2d<std::vector<int>>`: cells of [`GRID`], each listing the lines (by the
/// index the next global line would get) with an endpoint in it.
#[derive(Default)]
struct Grid {
    cells: HashMap<(i64, i64), Vec<usize>>,
}

impl Grid {
    /// The cell of `p`: its own if it exists, else the nearest existing neighbour (Manhattan
    /// distance, the first found in x-then-y order), else its own (created).
    fn align(&mut self, p: DVec2) -> (i64, i64) {
        let mut ix = (p.x / GRID).round() as i64;
        let mut iy = (p.y / GRID).round() as i64;
        if !self.cells.contains_key(&(ix, iy)) {
            let (ox, oy) = (ix, iy);
            let mut dist = 10;
            for jx in ox - 1..=ox + 1 {
                for jy in oy - 1..=oy + 1 {
                    if !self.cells.contains_key(&(jx, jy)) {
                        continue;
                    }
                    let d = (ox - jx).abs() + (oy - jy).abs();
                    if d < dist {
                        dist = d;
                        ix = jx;
                        iy = jy;
                    }
                }
            }
        }
        self.cells.entry((ix, iy)).or_default();
        (ix, iy)
    }

    fn snap(&mut self, p: DVec2) -> DVec2 {
        let (ix, iy) = self.align(p);
        DVec2::new(ix as f64 * GRID, iy as f64 * GRID)
    }

    fn data(&mut self, p: DVec2) -> &mut Vec<usize> {
        let key = self.align(p);
        self.cells.entry(key).or_default()
    }

    fn eq(&mut self, a: DVec2, b: DVec2) -> bool {
        let a = self.snap(a);
        let b = self.snap(b);
        (a.x - b.x).abs() < GRID && (a.y - b.y).abs() < GRID
    }
}

#[derive(Clone, Copy)]
struct Line {
    idx: [usize; 2],
    disabled: bool,
}

/// Why a group failed, as 2021.01's exceptions: a value that is no number, or a vertex missing.
enum Fail {
    Value,
    Range,
}

/// The state of 2021.01's reading loop.
struct Reader<'a> {
    layername: &'a str,
    origin: DVec2,
    scale: f64,
    frag: &'a Fragments,
    grid: Grid,
    points: Vec<DVec2>,
    lines: Vec<Line>,
    blockdata: HashMap<String, Vec<Line>>,
    in_entities: bool,
    in_blocks: bool,
    current_block: String,
    mode: String,
    layer: String,
    name: String,
    iddata: String,
    dimtype: i32,
    coords: [[f64; 2]; 7],
    xverts: Vec<f64>,
    yverts: Vec<f64>,
    radius: f64,
    arc_start: f64,
    arc_stop: f64,
    ellipse_start: f64,
    ellipse_stop: f64,
    unsupported: Vec<(String, u32)>,
    dims: Vec<Dim>,
}

fn num(s: &str) -> Result<f64, Fail> {
    s.parse::<f64>().map_err(|_| Fail::Value)
}

fn at(v: &[f64], i: usize) -> Result<f64, Fail> {
    v.get(i).copied().ok_or(Fail::Range)
}

fn cos_deg(a: f64) -> f64 {
    crate::eval::builtins::trig::cos_degrees(a)
}

fn sin_deg(a: f64) -> f64 {
    crate::eval::builtins::trig::sin_degrees(a)
}

impl Reader<'_> {
    fn layer_ok(&self) -> bool {
        self.layername.is_empty() || self.layername == self.layer
    }

    fn add_point(&mut self, p: DVec2) -> usize {
        self.points.push(p);
        self.points.len() - 1
    }

    /// 2021.01's `ADD_LINE`.
    fn add_line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64) {
        if !self.in_entities && !self.in_blocks {
            return;
        }
        if self.in_entities && !self.layer_ok() {
            return;
        }
        let p1 = self.grid.snap(DVec2::new(x1, y1));
        let p2 = self.grid.snap(DVec2::new(x2, y2));
        let n = self.lines.len();
        self.grid.data(p1).push(n);
        self.grid.data(p2).push(n);
        if self.in_entities {
            let idx = [self.add_point(p1), self.add_point(p2)];
            self.lines.push(Line {
                idx,
                disabled: false,
            });
        }
        if self.in_blocks && !self.current_block.is_empty() {
            let idx = [self.add_point(p1), self.add_point(p2)];
            self.blockdata
                .entry(self.current_block.clone())
                .or_default()
                .push(Line {
                    idx,
                    disabled: false,
                });
        }
    }

    fn segments(&mut self, c: DVec2, r: f64, start: f64, sweep: f64, n: usize) {
        for i in 0..n {
            let a1 = start + sweep * i as f64 / n as f64;
            let a2 = start + sweep * (i + 1) as f64 / n as f64;
            self.add_line(
                cos_deg(a1) * r + c.x,
                sin_deg(a1) * r + c.y,
                cos_deg(a2) * r + c.x,
                sin_deg(a2) * r + c.y,
            );
        }
    }

    /// Draws the entity that a code 0 ends.
    fn finish_entity(&mut self) -> Result<(), Fail> {
        let (xs, ys) = (std::mem::take(&mut self.xverts), std::mem::take(&mut self.yverts));
        let r = self.finish_with(&xs, &ys);
        self.xverts = xs;
        self.yverts = ys;
        r
    }

    fn finish_with(&mut self, xs: &[f64], ys: &[f64]) -> Result<(), Fail> {
        match self.mode.as_str() {
            "SECTION" => {
                self.in_entities = self.iddata == "ENTITIES";
                self.in_blocks = self.iddata == "BLOCKS";
            }
            "LINE" => {
                let (x1, y1, x2, y2) = (at(xs, 0)?, at(ys, 0)?, at(xs, 1)?, at(ys, 1)?);
                self.add_line(x1, y1, x2, y2);
            }
            "LWPOLYLINE" => {
                let n = xs.len().max(ys.len());
                for i in 1..n {
                    let (x1, y1) = (at(xs, i - 1)?, at(ys, i - 1)?);
                    let (x2, y2) = (at(xs, i % n)?, at(ys, i % n)?);
                    self.add_line(x1, y1, x2, y2);
                }
                if self.dimtype & 1 != 0 {
                    let last = n.checked_sub(1).ok_or(Fail::Range)?;
                    let (x1, y1) = (at(xs, last)?, at(ys, last)?);
                    let (x2, y2) = (at(xs, 0)?, at(ys, 0)?);
                    self.add_line(x1, y1, x2, y2);
                }
            }
            "CIRCLE" => {
                let n = self.frag.for_radius(self.radius) as usize;
                let c = DVec2::new(at(xs, 0)?, at(ys, 0)?);
                self.segments(c, self.radius, 0.0, 360.0, n);
            }
            "ARC" => {
                let c = DVec2::new(at(xs, 0)?, at(ys, 0)?);
                let n = self.frag.for_radius(self.radius) as f64;
                if self.arc_start.is_finite() && self.arc_stop.is_finite() {
                    while self.arc_start > self.arc_stop {
                        self.arc_stop += 360.0;
                    }
                }
                let sweep = self.arc_stop - self.arc_start;
                let n = (n * sweep / 360.0).ceil();
                let n = if n.is_finite() && n > 0.0 {
                    n.min(1e7) as usize
                } else {
                    0
                };
                self.segments(c, self.radius, self.arc_start, sweep, n);
            }
            "ELLIPSE" => self.ellipse(xs, ys)?,
            "INSERT" => {
                let block = self.blockdata.entry(self.iddata.clone()).or_default().clone();
                let a = self.arc_start;
                let (sx, sy) = (self.ellipse_start, self.ellipse_stop);
                for l in block {
                    let p = [self.points[l.idx[0]], self.points[l.idx[1]]];
                    let (lx1, ly1) = (p[0].x * sx, p[0].y * sy);
                    let (lx2, ly2) = (p[1].x * sx, p[1].y * sy);
                    let (x0, y0) = (at(xs, 0)?, at(ys, 0)?);
                    let s = self.scale;
                    self.add_line(
                        (cos_deg(a) * lx1 - sin_deg(a) * ly1) * s + x0,
                        (sin_deg(a) * lx1 + cos_deg(a) * ly1) * s + y0,
                        (cos_deg(a) * lx2 - sin_deg(a) * ly2) * s + x0,
                        (sin_deg(a) * lx2 + cos_deg(a) * ly2) * s + y0,
                    );
                }
            }
            "DIMENSION" if self.layer_ok() => self.dims.push(Dim {
                kind: self.dimtype,
                coords: self.coords,
                angle: self.arc_start,
                length: self.radius,
                name: self.name.clone(),
            }),
            "DIMENSION" => {}
            "BLOCK" => self.current_block = self.iddata.clone(),
            "ENDBLK" => self.current_block.clear(),
            "ENDSEC" => {}
            _ => {
                if self.in_blocks || (self.in_entities && self.layer_ok()) {
                    match self.unsupported.iter_mut().find(|(m, _)| *m == self.mode) {
                        Some((_, n)) => *n += 1,
                        None => self.unsupported.push((self.mode.clone(), 1)),
                    }
                }
            }
        }
        Ok(())
    }

    fn ellipse(&mut self, xs: &[f64], ys: &[f64]) -> Result<(), Fail> {
        use std::f64::consts::PI;
        if self.ellipse_start.is_finite() && self.ellipse_stop.is_finite() {
            while self.ellipse_start > self.ellipse_stop {
                self.ellipse_stop += 2.0 * PI;
            }
        }
        let center = DVec2::new(at(xs, 0)?, at(ys, 0)?);
        let ce = DVec2::new(at(xs, 1)?, at(ys, 1)?);
        let r_major = (ce.x * ce.x + ce.y * ce.y).sqrt();
        let cosval = (ce.x / r_major).clamp(-1.0, 1.0);
        let mut rot = cosval.acos();
        if ce.y < 0.0 {
            rot = 2.0 * PI - rot;
        }
        let r_minor = r_major * self.radius;
        let sweep = self.ellipse_stop - self.ellipse_start;
        let n = self.frag.for_radius(r_major) as f64;
        let n = (n * sweep / (2.0 * PI)).ceil();
        // 2021.01 draws n + 1 points; a NaN or negative count draws none.
        let n = if n.is_finite() && n >= 0.0 {
            n.min(1e7) as i64
        } else if n == f64::INFINITY {
            1e7 as i64
        } else {
            -1
        };
        let mut p1 = DVec2::ZERO;
        for i in 0..=n {
            let a = self.ellipse_start + sweep * i as f64 / n as f64;
            let p2 = DVec2::new(a.cos() * r_major, a.sin() * r_minor);
            let p2r = DVec2::new(
                rot.cos() * p2.x - rot.sin() * p2.y + center.x,
                rot.sin() * p2.x + rot.cos() * p2.y + center.y,
            );
            if i > 0 {
                self.add_line(p1.x, p1.y, p2r.x, p2r.y);
            }
            p1 = p2r;
        }
        Ok(())
    }

    /// Reads one group (code and value); `Err` as 2021.01's exceptions.
    fn group(&mut self, id: i32, data: &str) -> Result<(), Fail> {
        if (10..=16).contains(&id) {
            let i = (id - 10) as usize;
            let v = num(data)?;
            self.coords[i][0] = if self.in_blocks {
                v
            } else if matches!(id, 11 | 12 | 16) {
                v * self.scale
            } else {
                (v - self.origin.x) * self.scale
            };
        }
        if (20..=26).contains(&id) {
            let i = (id - 20) as usize;
            let v = num(data)?;
            self.coords[i][1] = if self.in_blocks {
                v
            } else if matches!(id, 21 | 22 | 26) {
                v * self.scale
            } else {
                (v - self.origin.y) * self.scale
            };
        }
        match id {
            0 => {
                self.finish_entity()?;
                self.mode = data.to_string();
                self.layer.clear();
                self.name.clear();
                self.iddata.clear();
                self.dimtype = 0;
                self.coords = [[0.0; 2]; 7];
                self.xverts.clear();
                self.yverts.clear();
                self.radius = 0.0;
                self.arc_start = 0.0;
                self.arc_stop = 0.0;
                self.ellipse_start = 0.0;
                self.ellipse_stop = 0.0;
                if self.mode == "INSERT" {
                    self.ellipse_start = 1.0;
                    self.ellipse_stop = 1.0;
                }
            }
            1 => self.name = data.to_string(),
            2 => self.iddata = data.to_string(),
            8 => self.layer = data.to_string(),
            10 | 11 => {
                let v = num(data)?;
                let v = if self.in_blocks {
                    v
                } else {
                    (v - self.origin.x) * self.scale
                };
                self.xverts.push(v);
            }
            20 | 21 => {
                let v = num(data)?;
                let v = if self.in_blocks {
                    v
                } else {
                    (v - self.origin.y) * self.scale
                };
                self.yverts.push(v);
            }
            40 => {
                let v = num(data)?;
                self.radius = if self.in_blocks { v } else { v * self.scale };
            }
            41 => self.ellipse_start = num(data)?,
            50 => self.arc_start = num(data)?,
            42 => self.ellipse_stop = num(data)?,
            51 => self.arc_stop = num(data)?,
            70 => self.dimtype = data.parse::<i32>().map_err(|_| Fail::Value)?,
            _ => {}
        }
        Ok(())
    }
}

/// `std::getline` over `text`: the next line and whether the end was reached.
struct Lines<'a> {
    rest: &'a str,
    eof: bool,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> &'a str {
        if self.rest.is_empty() {
            self.eof = true;
            return "";
        }
        match self.rest.find('\n') {
            Some(i) => {
                let l = &self.rest[..i];
                self.rest = &self.rest[i + 1..];
                l
            }
            None => {
                let l = self.rest;
                self.rest = "";
                self.eof = true;
                l
            }
        }
    }
}

/// Reads DXF text as 2021.01's `DxfData` constructor does; `path` names the file in warnings.
pub fn parse(
    text: &str,
    path: &Path,
    layername: &str,
    origin: DVec2,
    scale: f64,
    frag: &Fragments,
) -> DxfData {
    let filename = path.to_string_lossy();
    let mut warnings = Vec::new();
    let mut r = Reader {
        layername,
        origin,
        scale,
        frag,
        grid: Grid::default(),
        points: Vec::new(),
        lines: Vec::new(),
        blockdata: HashMap::new(),
        in_entities: false,
        in_blocks: false,
        current_block: String::new(),
        mode: String::new(),
        layer: String::new(),
        name: String::new(),
        iddata: String::new(),
        dimtype: 0,
        coords: [[0.0; 2]; 7],
        xverts: Vec::new(),
        yverts: Vec::new(),
        radius: 0.0,
        arc_start: 0.0,
        arc_stop: 0.0,
        ellipse_start: 0.0,
        ellipse_stop: 0.0,
        unsupported: Vec::new(),
        dims: Vec::new(),
    };
    let mut lines = Lines {
        rest: text,
        eof: false,
    };
    while !lines.eof {
        let id_str = lines.next_line().trim();
        let data = lines.next_line().trim();
        let Ok(id) = id_str.parse::<i32>() else {
            if !lines.eof {
                warnings.push(format!("Illegal ID '{id_str}' in `{filename}'"));
            }
            break;
        };
        match r.group(id, data) {
            Ok(()) => {}
            Err(Fail::Value) => warnings.push(format!("Illegal value '{data}'in `{filename}'")),
            Err(Fail::Range) => warnings.push(format!(
                "Not enough input values for {data}. in '{filename}'"
            )),
        }
    }
    let shown = relative_name(path);
    for (mode, n) in &r.unsupported {
        warnings.push(if layername.is_empty() {
            format!("Unsupported DXF Entity '{mode}' ({n:x}) in {}.", quoted(&shown))
        } else {
            format!("Unsupported DXF Entity '{mode}' ({n:x}) in layer '{layername}' of {shown}")
        });
    }
    let paths = chain(&mut r.grid, &r.points, &mut r.lines);
    let mut data = DxfData {
        points: r.points,
        paths,
        dims: r.dims,
        warnings,
    };
    fixup_path_direction(&mut data);
    data
}

/// 2021.01's path extraction: open paths (from a line end no other enabled line shares),
/// then closed ones, in the order of the lines.
fn chain(grid: &mut Grid, points: &[DVec2], lines: &mut [Line]) -> Vec<DxfPath> {
    let mut paths = Vec::new();
    let mut enabled: BTreeSet<usize> = (0..lines.len()).collect();
    let cell = |grid: &mut Grid, p: DVec2| -> Vec<usize> { grid.data(p).clone() };
    // Follows the path from (line, point) until no enabled line continues it.
    let follow = |grid: &mut Grid,
                  lines: &mut [Line],
                  enabled: &mut BTreeSet<usize>,
                  mut line: usize,
                  mut point: usize,
                  closed: bool|
     -> DxfPath {
        let mut path = DxfPath {
            indices: vec![lines[line].idx[point]],
            closed,
        };
        loop {
            let end = lines[line].idx[1 - point];
            path.indices.push(end);
            let rp = points[end];
            lines[line].disabled = true;
            enabled.remove(&line);
            let mut next = None;
            for k in cell(grid, rp) {
                if k >= lines.len() || lines[k].disabled {
                    continue;
                }
                if grid.eq(rp, points[lines[k].idx[0]]) {
                    next = Some((k, 0));
                    break;
                }
                if grid.eq(rp, points[lines[k].idx[1]]) {
                    next = Some((k, 1));
                    break;
                }
            }
            match next {
                Some((k, p)) => {
                    line = k;
                    point = p;
                }
                None => break,
            }
        }
        path
    };
    'open: while !enabled.is_empty() {
        let mut start = None;
        'search: for &idx in enabled.iter() {
            for j in 0..2 {
                let lv = cell(grid, points[lines[idx].idx[j]]);
                let shared = lv
                    .iter()
                    .any(|&k| k != idx && k < lines.len() && !lines[k].disabled);
                if !shared {
                    start = Some((idx, j));
                    break 'search;
                }
            }
        }
        let Some((idx, j)) = start else {
            break 'open;
        };
        let p = follow(grid, lines, &mut enabled, idx, j, false);
        paths.push(p);
    }
    while let Some(&first) = enabled.iter().next() {
        let p = follow(grid, lines, &mut enabled, first, 0, true);
        paths.push(p);
    }
    paths
}

/// 2021.01's `fixup_path_direction` (stops at the first open path, so only files without open
/// paths are turned).
fn fixup_path_direction(data: &mut DxfData) {
    for path in &mut data.paths {
        if !path.closed {
            break;
        }
        let n = path.indices.len();
        if n < 2 {
            continue;
        }
        let pts = &data.points;
        let mut min_x = pts[path.indices[0]].x;
        let mut b = 0;
        for (j, &i) in path.indices.iter().enumerate().skip(1) {
            if pts[i].x < min_x {
                min_x = pts[i].x;
                b = j;
            }
        }
        let a = if b == 0 { n - 2 } else { b - 1 };
        let c = if b == n - 1 { 1 } else { b + 1 };
        let pb = pts[path.indices[b]];
        let va = pts[path.indices[a]] - pb;
        let vc = pts[path.indices[c]] - pb;
        if va.x.atan2(va.y) < vc.x.atan2(vc.y) {
            path.indices.reverse();
        }
    }
}

/// What `dxf_dim` measures for the first DIMENSION named `name` (any, if empty): `Ok(None)`
/// when there is none, `Err(())` when its type is not supported (2021.01's two warnings).
pub fn dimension(data: &DxfData, name: &str) -> Option<Result<f64, ()>> {
    let d = data.dims.iter().find(|d| name.is_empty() || d.name == name)?;
    let c = &d.coords;
    let atan2_deg = crate::eval::builtins::trig::atan2_degrees;
    Some(match d.kind & 7 {
        0 => {
            let (x, y) = (c[4][0] - c[3][0], c[4][1] - c[3][1]);
            Ok((x * cos_deg(d.angle) + y * sin_deg(d.angle)).abs())
        }
        1 => {
            let (x, y) = (c[4][0] - c[3][0], c[4][1] - c[3][1]);
            Ok((x * x + y * y).sqrt())
        }
        2 => {
            let a1 = atan2_deg(c[0][0] - c[5][0], c[0][1] - c[5][1]);
            let a2 = atan2_deg(c[4][0] - c[3][0], c[4][1] - c[3][1]);
            Ok((a1 - a2).abs())
        }
        3 | 4 => {
            let (x, y) = (c[5][0] - c[0][0], c[5][1] - c[0][1]);
            Ok((x * x + y * y).sqrt())
        }
        6 => Ok(if d.kind & 64 != 0 { c[3][0] } else { c[3][1] }),
        _ => Err(()),
    })
}

/// What `dxf_cross` finds: the intersection of the lines through the first two one-segment
/// paths; `None` when there are fewer or they are parallel.
pub fn cross(data: &DxfData) -> Option<DVec2> {
    let mut c = Vec::with_capacity(4);
    for p in &data.paths {
        if p.indices.len() != 2 {
            continue;
        }
        c.push(data.points[p.indices[0]]);
        c.push(data.points[p.indices[1]]);
        if c.len() == 4 {
            let (p1, p2, p3, p4) = (c[0], c[1], c[2], c[3]);
            let dem = (p4.y - p3.y) * (p2.x - p1.x) - (p4.x - p3.x) * (p2.y - p1.y);
            if dem == 0.0 {
                return None;
            }
            let ua = ((p4.x - p3.x) * (p1.y - p3.y) - (p4.y - p3.y) * (p1.x - p3.x)) / dem;
            return Some(DVec2::new(p1.x + ua * (p2.x - p1.x), p1.y + ua * (p2.y - p1.y)));
        }
    }
    None
}
