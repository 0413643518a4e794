//! OpenSCAD 2021.01's PNG-export camera, reproduced exactly.
//!
//! What the user gave ([`CameraSpec`]: `--camera`, `--viewall`, `--autocenter`,
//! `--projection`, `--imgsize` and the file's top-level `$vpt/$vpr/$vpd/$vpf`) is resolved
//! against the model's bounding box into a [`Camera`] the way `get_camera` and
//! `Camera::updateView` (`@2021.01:src/openscad.cc`, `src/Camera.cc`) and `setupCamera`
//! (`src/export_png.cc`) do, and the camera reproduces the fixed-function OpenGL transforms
//! of `GLView::setupCamera` (`@2021.01:src/GLView.cc`):
//!
//! - modelview (world → eye) = `gluLookAt(eye=(0,−d,0), centre=0, up=z) · Rx(object_rot.x) ·
//!   Ry(object_rot.y) · Rz(object_rot.z) · T(−vpt)`, with `object_rot = (90−vpr.x, −vpr.y,
//!   −vpr.z)` wrapped to `[0, 360)` as `Camera::setVpr` does;
//! - perspective: `gluPerspective(fovy=fov, aspect=w/h, near=0.1·d, far=100·d)`;
//! - orthogonal: half-height `d·tan(fov/2)`, `glOrtho(±h·aspect, ±h, −100·d, 100·d)`.
//!
//! Pixel coordinates have x to the right and y down (the PNG's row order), `(0, 0)` the top
//! left corner of the image and `(w, h)` the bottom right one; the centre of pixel `(i, j)` is
//! `(i + 0.5, j + 0.5)`.
//!
//! Nothing here panics: NaN or infinite numbers, a zero distance or a zero image size give a
//! camera whose rays are not valid (`Ray::is_valid`) and trace nothing.

use glam::{DAffine3, DMat3, DVec3};

use super::ray::Ray;
use crate::csg::Aabb;

/// OpenSCAD's default field of view, degrees (`DEFAULT_FOV`).
pub const DEFAULT_FOV: f64 = 22.5;
/// OpenSCAD's default viewer distance (`DEFAULT_DISTANCE`), also the distance for an empty
/// model under viewall.
pub const DEFAULT_DISTANCE: f64 = 140.0;
/// OpenSCAD's default `$vpr`.
pub const DEFAULT_VPR: DVec3 = DVec3::new(55.0, 0.0, 25.0);
/// OpenSCAD's default image width (`RenderSettings::img_width`).
pub const DEFAULT_WIDTH: u32 = 512;
/// OpenSCAD's default image height (`RenderSettings::img_height`).
pub const DEFAULT_HEIGHT: u32 = 512;

/// The warning OpenSCAD prints when `$vp*` variables switch the automatic camera off.
pub const VP_OVERRIDE_WARNING: &str = "Viewall and autocenter disabled in favor of $vp*";

/// How eye space is projected onto the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Projection {
    /// `gluPerspective` (OpenSCAD's default).
    #[default]
    Perspective,
    /// `glOrtho`.
    Orthogonal,
}

/// The `--camera` the user gave.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CameraView {
    /// No `--camera`: the default view, with viewall and autocenter switched on.
    #[default]
    Default,
    /// `--camera=tx,ty,tz,rx,ry,rz,d`: `$vpt`, `$vpr` and `$vpd`.
    Gimbal {
        /// `$vpt`, the point looked at.
        translate: DVec3,
        /// `$vpr`, degrees.
        rotate: DVec3,
        /// `$vpd`, the distance from the eye to `translate`.
        distance: f64,
    },
    /// `--camera=ex,ey,ez,cx,cy,cz`: the eye and the point looked at.
    Vector {
        /// Where the eye is.
        eye: DVec3,
        /// The point looked at.
        center: DVec3,
    },
}

impl CameraView {
    /// The gimbal form of this view, as `Camera::setup` converts a vector camera: `$vpt` =
    /// centre, `$vpd` = |centre − eye|, and the rotation from dir = centre − eye
    /// (`object_rot.z = −atan2(dir.y, dir.x) + 90`, or 0 looking down / 180 looking up when
    /// dir.x = dir.y = 0; `object_rot.y = 0`; `object_rot.x = −atan2(dir.z, |dir.xy|)`),
    /// reported as `$vpr = (90 − object_rot.x, −object_rot.y, −object_rot.z)` wrapped to
    /// `[0, 360)`. `None` for [`CameraView::Default`].
    pub fn to_gimbal(&self) -> Option<(DVec3, DVec3, f64)> {
        match *self {
            CameraView::Default => None,
            CameraView::Gimbal {
                translate,
                rotate,
                distance,
            } => Some((translate, rotate, distance)),
            CameraView::Vector { eye, center } => {
                let (rot, d) = vector_object_rot(eye, center);
                let vpr = DVec3::new(wrap(90.0 - rot.x), wrap(-rot.y), wrap(-rot.z));
                Some((center, vpr, d))
            }
        }
    }
}

/// The file's top-level `$vpt/$vpr/$vpd/$vpf`, each if it was assigned a usable value (a
/// `$vpt`/`$vpr` given as a 2-vector has z = 0, as `Value::getVec3` does).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ViewportVars {
    /// `$vpt`.
    pub vpt: Option<DVec3>,
    /// `$vpr`, degrees.
    pub vpr: Option<DVec3>,
    /// `$vpd`.
    pub vpd: Option<f64>,
    /// `$vpf`, degrees.
    pub vpf: Option<f64>,
}

impl ViewportVars {
    /// The `$vp*` values an evaluation found ([`crate::eval::Viewport`]).
    pub fn of(vp: &crate::eval::Viewport) -> ViewportVars {
        ViewportVars {
            vpt: vp.vpt.map(DVec3::from_array),
            vpr: vp.vpr.map(DVec3::from_array),
            vpd: vp.vpd,
            vpf: vp.vpf,
        }
    }

    /// Whether any of them is set.
    pub fn any(&self) -> bool {
        self.vpt.is_some() || self.vpr.is_some() || self.vpd.is_some() || self.vpf.is_some()
    }
}

/// Everything the user said about the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpec {
    /// `--camera`.
    pub view: CameraView,
    /// `--viewall` was given (implied when there is no `--camera`).
    pub viewall: bool,
    /// `--autocenter` was given (implied when there is no `--camera`). As in 2021.01 it only
    /// has an effect together with viewall.
    pub autocenter: bool,
    /// `--projection`.
    pub projection: Projection,
    /// Field of view, degrees (22.5 unless `$vpf` says otherwise).
    pub fov: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The file's `$vp*` variables.
    pub vars: ViewportVars,
}

impl Default for CameraSpec {
    fn default() -> CameraSpec {
        CameraSpec {
            view: CameraView::Default,
            viewall: false,
            autocenter: false,
            projection: Projection::Perspective,
            fov: DEFAULT_FOV,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            vars: ViewportVars::default(),
        }
    }
}

/// A resolved camera: the transforms OpenSCAD's offscreen view sets up.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    projection: Projection,
    /// `object_trans` = −vpt.
    object_trans: DVec3,
    /// `object_rot`, degrees.
    object_rot: DVec3,
    distance: f64,
    fov: f64,
    width: u32,
    height: u32,
    viewall: bool,
    autocenter: bool,
    warning: Option<&'static str>,
    /// World → eye.
    view: DAffine3,
    /// Eye → world.
    inv: DAffine3,
    /// tan(fov / 2).
    tan_half: f64,
}

/// `fmod(360 + angle, 360)`, OpenSCAD's `wrap` (angles below −360 stay negative).
fn wrap(angle: f64) -> f64 {
    (360.0 + angle) % 360.0
}

/// `object_rot` and the distance of a vector camera (`Camera::setup`, 6 numbers).
fn vector_object_rot(eye: DVec3, center: DVec3) -> (DVec3, f64) {
    let dir = center - eye;
    let d = dir.length();
    let z = if dir.y == 0.0 && dir.x == 0.0 {
        if dir.z < 0.0 { 0.0 } else { 180.0 }
    } else {
        -atan2_degrees(dir.y, dir.x) + 90.0
    };
    let xy = DVec3::new(dir.x, dir.y, 0.0).length();
    let x = -atan2_degrees(dir.z, xy);
    (DVec3::new(x, 0.0, z), d)
}

/// `atan2` in degrees.
fn atan2_degrees(y: f64, x: f64) -> f64 {
    y.atan2(x).to_degrees()
}

/// `sin`/`cos` of degrees, exact at multiples of 90° (as OpenSCAD's `sin_degrees` is; the
/// rotations `glRotated` builds differ from these by rounding only).
fn sin_cos_degrees(a: f64) -> (f64, f64) {
    if !a.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let m = a.rem_euclid(360.0);
    if m == 0.0 {
        (0.0, 1.0)
    } else if m == 90.0 {
        (1.0, 0.0)
    } else if m == 180.0 {
        (0.0, -1.0)
    } else if m == 270.0 {
        (-1.0, 0.0)
    } else {
        a.to_radians().sin_cos()
    }
}

/// `glRotated(angle, axis)` for a unit coordinate axis (0 = x, 1 = y, 2 = z).
fn rotation(axis: usize, angle: f64) -> DMat3 {
    let (s, c) = sin_cos_degrees(angle);
    match axis {
        0 => DMat3::from_cols(
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, c, s),
            DVec3::new(0.0, -s, c),
        ),
        1 => DMat3::from_cols(
            DVec3::new(c, 0.0, -s),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(s, 0.0, c),
        ),
        _ => DMat3::from_cols(
            DVec3::new(c, s, 0.0),
            DVec3::new(-s, c, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ),
    }
}

/// GLU's `normalize`: a zero vector stays zero.
fn glu_normalize(v: DVec3) -> DVec3 {
    let r = v.length();
    if r == 0.0 { v } else { v / r }
}

/// `gluLookAt` as GLU (Mesa's libGLU) builds it.
fn glu_look_at(eye: DVec3, center: DVec3, up: DVec3) -> DAffine3 {
    let f = glu_normalize(center - eye);
    let s = glu_normalize(f.cross(up));
    let u = s.cross(f);
    // Rows s, u, −f.
    let m = DMat3::from_cols(
        DVec3::new(s.x, u.x, -f.x),
        DVec3::new(s.y, u.y, -f.y),
        DVec3::new(s.z, u.z, -f.z),
    );
    DAffine3 {
        matrix3: m,
        translation: m * -eye,
    }
}

impl Camera {
    /// Resolves what the user gave against the model's bounding box (`None` or an empty box:
    /// no geometry), as OpenSCAD 2021.01's PNG export does:
    ///
    /// 1. no `--camera`: the default view (`$vpr = [55,0,25]`, `$vpt = 0`, `$vpd = 140`) with
    ///    viewall and autocenter on; a gimbal or vector camera is "locked";
    /// 2. an unlocked camera takes the file's `$vp*` values; if any was set and viewall or
    ///    autocenter was on, both are switched off ([`Camera::warning`] says so);
    /// 3. viewall (only): an empty box gives `vpt = 0, d = 140`; otherwise autocenter sets
    ///    `vpt` = the box centre, then `d = (|centre − vpt| + |max − min| / 2) / sin(fov/2)`.
    pub fn resolve(spec: &CameraSpec, bbox: Option<Aabb>) -> Camera {
        let mut object_trans = DVec3::ZERO;
        let mut object_rot = DVec3::new(
            wrap(90.0 - DEFAULT_VPR.x),
            wrap(-DEFAULT_VPR.y),
            wrap(-DEFAULT_VPR.z),
        );
        let mut distance = DEFAULT_DISTANCE;
        let mut fov = spec.fov;
        let mut viewall = spec.viewall;
        let mut autocenter = spec.autocenter;
        let mut warning = None;
        let locked = match spec.view {
            CameraView::Default => {
                viewall = true;
                autocenter = true;
                false
            }
            CameraView::Gimbal {
                translate,
                rotate,
                distance: d,
            } => {
                object_trans = -translate;
                object_rot = DVec3::new(wrap(90.0 - rotate.x), wrap(-rotate.y), wrap(-rotate.z));
                distance = d;
                true
            }
            CameraView::Vector { eye, center } => {
                let (rot, d) = vector_object_rot(eye, center);
                object_trans = -center;
                object_rot = rot;
                distance = d;
                true
            }
        };
        if !locked {
            let v = &spec.vars;
            if let Some(r) = v.vpr {
                object_rot = DVec3::new(wrap(90.0 - r.x), wrap(-r.y), wrap(-r.z));
            }
            if let Some(t) = v.vpt {
                object_trans = -t;
            }
            if let Some(d) = v.vpd {
                distance = d;
            }
            if let Some(f) = v.vpf {
                fov = f;
            }
            if v.any() && (viewall || autocenter) {
                warning = Some(VP_OVERRIDE_WARNING);
                viewall = false;
                autocenter = false;
            }
        }
        if viewall {
            match bbox.filter(|b| !b.is_empty()) {
                None => {
                    object_trans = DVec3::ZERO;
                    distance = DEFAULT_DISTANCE;
                }
                Some(b) => {
                    let centre = (b.min + b.max) / 2.0;
                    if autocenter {
                        object_trans = -centre;
                    }
                    let bbox_radius = (b.max - b.min).length() / 2.0;
                    let radius = (centre + object_trans).length() + bbox_radius;
                    distance = radius / sin_cos_degrees(fov / 2.0).0;
                }
            }
        }
        let look = glu_look_at(
            DVec3::new(0.0, -distance, 0.0),
            DVec3::ZERO,
            DVec3::new(0.0, 0.0, 1.0),
        );
        let rot = rotation(0, object_rot.x) * rotation(1, object_rot.y) * rotation(2, object_rot.z);
        let model = DAffine3 {
            matrix3: rot,
            translation: rot * object_trans,
        };
        let view = look * model;
        Camera {
            projection: spec.projection,
            object_trans,
            object_rot,
            distance,
            fov,
            width: spec.width,
            height: spec.height,
            viewall,
            autocenter,
            warning,
            view,
            inv: view.inverse(),
            tan_half: (fov / 2.0).to_radians().tan(),
        }
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// `$vpt`: the point looked at.
    pub fn vpt(&self) -> DVec3 {
        -self.object_trans
    }

    /// `$vpr` as OpenSCAD reports it (`Camera::getVpr`, degrees wrapped to `[0, 360)`).
    pub fn vpr(&self) -> DVec3 {
        DVec3::new(
            wrap(90.0 - self.object_rot.x),
            wrap(-self.object_rot.y),
            wrap(-self.object_rot.z),
        )
    }

    /// `object_rot`, the angles of `glRotated` in the modelview (degrees).
    pub fn object_rot(&self) -> DVec3 {
        self.object_rot
    }

    /// `$vpd`: the distance from the eye to `$vpt`.
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// `$vpf`: the vertical field of view in degrees.
    pub fn fov(&self) -> f64 {
        self.fov
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether viewall was applied.
    pub fn viewall(&self) -> bool {
        self.viewall
    }

    /// Whether autocenter was on (it moves the camera only together with viewall).
    pub fn autocenter(&self) -> bool {
        self.autocenter
    }

    /// OpenSCAD's warning about the resolution, if it printed one (without `WARNING: `).
    pub fn warning(&self) -> Option<&'static str> {
        self.warning
    }

    /// The modelview: world → eye space (OpenGL's: the eye at the origin looking along −z,
    /// y up).
    pub fn modelview(&self) -> DAffine3 {
        self.view
    }

    /// Eye space → world (the inverse of [`Camera::modelview`]).
    pub fn inverse_modelview(&self) -> DAffine3 {
        self.inv
    }

    /// The eye's world position (`vpt` plus `d` back along the view direction). For the
    /// orthogonal projection the rays are parallel and start in the plane through this point.
    pub fn eye(&self) -> DVec3 {
        self.inv.translation
    }

    /// The unit world-space direction the camera looks along.
    pub fn forward(&self) -> DVec3 {
        glu_normalize(self.inv.matrix3 * DVec3::NEG_Z)
    }

    /// Image width / height (`aspectratio`).
    pub fn aspect(&self) -> f64 {
        self.width as f64 / self.height as f64
    }

    /// `(ndc_x, ndc_y)` in `[−1, 1]` of a pixel-coordinate point (y up).
    fn ndc(&self, px: f64, py: f64) -> (f64, f64) {
        (
            2.0 * px / self.width as f64 - 1.0,
            1.0 - 2.0 * py / self.height as f64,
        )
    }

    /// The ray through the point `(px, py)` in pixel coordinates (x right, y down, the centre
    /// of pixel `(i, j)` at `(i + 0.5, j + 0.5)`).
    ///
    /// Perspective: from the eye, with `dir` of eye-space z = −1, so `t` is the eye-space
    /// depth. Orthogonal: from the plane through the eye, `dir` a unit vector along the view,
    /// `t` again the depth (negative behind that plane, which OpenSCAD's `glOrtho` still
    /// shows). [`Camera::clip`] is the range of `t` OpenGL draws.
    pub fn ray(&self, px: f64, py: f64) -> Ray {
        let (nx, ny) = self.ndc(px, py);
        match self.projection {
            Projection::Perspective => {
                let dir = DVec3::new(nx * self.aspect() * self.tan_half, ny * self.tan_half, -1.0);
                Ray::new(self.eye(), self.inv.transform_vector3(dir))
            }
            Projection::Orthogonal => {
                let h = self.distance * self.tan_half;
                let o = DVec3::new(nx * h * self.aspect(), ny * h, 0.0);
                Ray::new(
                    self.inv.transform_point3(o),
                    self.inv.transform_vector3(DVec3::NEG_Z),
                )
            }
        }
    }

    /// The region the rays through the pixel-coordinate rectangle `[x0, x1] × [y0, y1]` sweep
    /// (for culling per tile).
    pub fn frustum(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> super::beam::Beam {
        use super::beam::Beam;
        let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)].map(|(x, y)| self.ray(x, y));
        match self.projection {
            Projection::Perspective => Beam::from_point(corners[0].origin, corners.map(|r| r.dir)),
            Projection::Orthogonal => {
                Beam::from_parallel(corners.map(|r| r.origin), corners[0].dir)
            }
        }
    }

    /// The range of ray parameter `t` inside OpenGL's near and far planes: perspective
    /// `[0.1·d, 100·d]`, orthogonal `[−100·d, 100·d]`.
    pub fn clip(&self) -> (f64, f64) {
        let d = self.distance;
        match self.projection {
            Projection::Perspective => (0.1 * d, 100.0 * d),
            Projection::Orthogonal => (-100.0 * d, 100.0 * d),
        }
    }

    /// A world point in eye space.
    pub fn to_eye(&self, p: DVec3) -> DVec3 {
        self.view.transform_point3(p)
    }

    /// The pixel-coordinate point a world point projects to (the inverse of
    /// [`Camera::ray`]). Perspective: a point behind the eye projects through it (mirrored)
    /// and one in the eye plane to infinity or NaN; check its depth with [`Camera::to_eye`].
    pub fn project(&self, p: DVec3) -> (f64, f64) {
        let e = self.to_eye(p);
        let (nx, ny) = match self.projection {
            Projection::Perspective => {
                let depth = -e.z;
                (
                    e.x / (depth * self.aspect() * self.tan_half),
                    e.y / (depth * self.tan_half),
                )
            }
            Projection::Orthogonal => {
                let h = self.distance * self.tan_half;
                (e.x / (h * self.aspect()), e.y / h)
            }
        };
        (
            (nx + 1.0) * self.width as f64 / 2.0,
            (1.0 - ny) * self.height as f64 / 2.0,
        )
    }

    /// A world-space normal rotated into eye space and normalised (`GL_NORMALIZE`), as
    /// OpenGL lights it. Not normalisable (zero, NaN) comes back unchanged.
    pub fn eye_normal(&self, n: DVec3) -> DVec3 {
        glu_normalize(self.view.matrix3 * n)
    }
}

fn parse_numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|p| {
            let p = p.trim();
            p.parse::<f64>()
                .map_err(|_| format!("'{p}' is not a number"))
        })
        .collect()
}

/// Parses `--camera`: 7 comma-separated numbers (`translate_x,y,z,rot_x,y,z,dist`, a gimbal
/// camera) or 6 (`eye_x,y,z,center_x,y,z`, a vector camera). The result has no other option
/// set (no viewall or autocenter, default projection, fov and size). OpenSCAD 2021.01 exits
/// on a wrong count and ignores the camera (with a message) when a part is not a number;
/// both are errors here. Whitespace around the numbers is allowed.
pub fn parse_camera(s: &str) -> Result<CameraSpec, String> {
    let count = s.split(',').count();
    if count != 6 && count != 7 {
        return Err(format!(
            "Camera setup requires either 7 numbers for Gimbal Camera or 6 numbers for Vector \
             Camera (got {count} values in '{s}')"
        ));
    }
    let n = parse_numbers(s)
        .map_err(|e| format!("Camera setup requires numbers as parameters: {e}"))?;
    let v = |i: usize| DVec3::new(n[i], n[i + 1], n[i + 2]);
    let view = if n.len() == 7 {
        CameraView::Gimbal {
            translate: v(0),
            rotate: v(3),
            distance: n[6],
        }
    } else {
        CameraView::Vector {
            eye: v(0),
            center: v(3),
        }
    };
    Ok(CameraSpec {
        view,
        ..CameraSpec::default()
    })
}

/// Parses `--imgsize=W,H`: two positive integers.
pub fn parse_imgsize(s: &str) -> Result<(u32, u32), String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 2 {
        return Err(format!("Need 2 numbers for imgsize (got '{s}')"));
    }
    let one = |p: &str| -> Result<u32, String> {
        match p.trim().parse::<u32>() {
            Ok(0) => Err(format!("image size must be positive (got '{s}')")),
            Ok(v) => Ok(v),
            Err(_) => Err(format!(
                "Need 2 numbers for imgsize ('{}' is not one)",
                p.trim()
            )),
        }
    };
    Ok((one(parts[0])?, one(parts[1])?))
}

/// Parses `--projection`: `o`, `ortho` or `orthogonal`; `p` or `perspective` (exact spelling,
/// as OpenSCAD compares).
pub fn parse_projection(s: &str) -> Result<Projection, String> {
    match s {
        "o" | "ortho" | "orthogonal" => Ok(Projection::Orthogonal),
        "p" | "perspective" => Ok(Projection::Perspective),
        _ => Err(format!(
            "projection needs to be 'o' or 'p' for ortho or perspective (got '{s}')"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_default_axes() {
        let m = glu_look_at(DVec3::new(0.0, -10.0, 0.0), DVec3::ZERO, DVec3::Z);
        // World +y is into the screen, +z up, +x right.
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(0.0, 0.0, -10.0));
        assert_eq!(m.transform_vector3(DVec3::Z), DVec3::Y);
        assert_eq!(m.transform_vector3(DVec3::X), DVec3::X);
    }

    #[test]
    fn wrap_matches_fmod() {
        assert_eq!(wrap(-25.0), 335.0);
        assert_eq!(wrap(35.0), 35.0);
        assert_eq!(wrap(-0.0), 0.0);
        assert_eq!(wrap(-400.0), -40.0);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        for spec in [
            CameraSpec {
                view: CameraView::Gimbal {
                    translate: DVec3::NAN,
                    rotate: DVec3::splat(f64::INFINITY),
                    distance: f64::NAN,
                },
                ..CameraSpec::default()
            },
            CameraSpec {
                view: CameraView::Vector {
                    eye: DVec3::ZERO,
                    center: DVec3::ZERO,
                },
                width: 0,
                height: 0,
                ..CameraSpec::default()
            },
            CameraSpec {
                fov: f64::NAN,
                projection: Projection::Orthogonal,
                ..CameraSpec::default()
            },
        ] {
            let c = Camera::resolve(&spec, Some(Aabb::EMPTY));
            let r = c.ray(0.5, 0.5);
            let _ = c.project(DVec3::ONE);
            let _ = c.eye_normal(DVec3::Z);
            assert!(!r.is_valid() || c.distance().is_finite());
        }
    }
}
