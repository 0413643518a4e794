//! What a render counted: rays ([`RenderStats`]) and the beam tracer's regions, candidates
//! and extra rays ([`BeamStats`]), summed over tiles (`--stats`).

/// What a render counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Rays from the camera.
    pub primary_rays: u64,
    /// Rays towards the light.
    pub shadow_rays: u64,
    /// What the beam tracer counted (zero for the other modes).
    pub beam: BeamStats,
}

impl std::ops::AddAssign for RenderStats {
    fn add_assign(&mut self, o: RenderStats) {
        self.primary_rays += o.primary_rays;
        self.shadow_rays += o.shadow_rays;
        self.beam += o.beam;
    }
}

/// Levels of the region tree counted in [`BeamStats::regions_per_depth`] (a 32-pixel tile
/// split to 1/16 pixel has 10; deeper levels, which edge tiles of odd sizes may reach, are
/// counted in the last).
pub const MAX_LEVELS: usize = 12;

/// What the beam tracer counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BeamStats {
    /// Regions visited at each level of the region tree (0 = root tiles).
    pub regions_per_depth: [u64; MAX_LEVELS],
    /// Regions found uniform.
    pub uniform: u64,
    /// Regions found ambiguous (split, or finished at the finest level).
    pub ambiguous: u64,
    /// Ambiguous regions at the finest level.
    pub finest_ambiguous: u64,
    /// Splits because the corners see different surfaces or cross candidates differently.
    pub split_edge: u64,
    /// Splits because a candidate in the beam is crossed by some corner rays and not others,
    /// or by none (a small object).
    pub split_small: u64,
    /// Splits because the light beam was not uniform (a shadow edge or a small shadow).
    pub split_shadow: u64,
    /// Sum over regions of their candidate list's length.
    pub candidates: u64,
    /// Light beams built (one per light test).
    pub light_beams: u64,
    /// Sum over light beams of their candidate list's length.
    pub light_candidates: u64,
    /// Rays aimed at candidates no corner ray met (finest level).
    pub extra_rays: u64,
    /// Shadow rays aimed at light candidates no corner's shadow ray met (finest level).
    pub extra_shadow_rays: u64,
    /// Candidates dropped as wholly behind an opaque face (occlusion).
    pub occluded: u64,
    /// The census of split pixels: how many pixels were split, by [`PixelClass`] (indexed by
    /// `PixelClass as usize`).
    pub split_pixels: [u64; PIXEL_CLASSES],
    /// The wall time spent in those pixels below the pixel level, by class (nanoseconds; not
    /// deterministic, unlike every other count here).
    pub split_pixel_ns: [u64; PIXEL_CLASSES],
    /// Split pixels coloured by the coverage estimator instead of subdivided.
    pub coverage_pixels: u64,
    /// Of those, the shadow edges (the rest are edges between two surfaces).
    pub coverage_shadow_pixels: u64,
    /// Pixels where the coverage estimator was tried and gave up (a third surface on a side
    /// or at a probe), then subdivided.
    pub coverage_fallbacks: u64,
    /// Rays the coverage estimator traced (bisection on the sides and curvature probes; they
    /// are counted in the primary rays too).
    pub coverage_rays: u64,
    /// Sub-pixel regions the contrast stop coloured from their corners instead of splitting.
    pub contrast_stops: u64,
    /// Finest regions whose samples were refined (`beam_refine`).
    pub refined: u64,
    /// Split pixels coloured from rays inside them instead of subdivided (sampled edges).
    pub sampled_pixels: u64,
    /// Pixels where the small objects found in their finest regions were raised to the
    /// visibility floor (one 8-bit level) instead of their estimated share.
    pub visibility_floor: u64,
}

/// How many classes [`PixelClass`] has.
pub const PIXEL_CLASSES: usize = 6;

/// What kind of split pixel a pixel is (the census of `--stats`, issue 19): decided from its
/// four corners and the reason its region was split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelClass {
    /// Two surfaces in a contiguous pattern at the corners, neither a cut wall: one silhouette
    /// edge, or one crease between two faces.
    Silhouette = 0,
    /// Two surfaces in a contiguous pattern, one a cut wall (a subtracted leaf's inside): a
    /// CSG edge.
    Csg = 1,
    /// The corners see one surface, but the crossings behind it differ (or another face of it
    /// may show between them).
    Hidden = 2,
    /// Three or four surfaces, or two in a diagonal pattern: several edges.
    Several = 3,
    /// The light beam was not uniform: a shadow edge.
    Shadow = 4,
    /// A candidate no corner ray meets: a small object.
    Small = 5,
}

impl PixelClass {
    /// Every class, in index order.
    pub const ALL: [PixelClass; PIXEL_CLASSES] = [
        PixelClass::Silhouette,
        PixelClass::Csg,
        PixelClass::Hidden,
        PixelClass::Several,
        PixelClass::Shadow,
        PixelClass::Small,
    ];

    /// The class's name in `--stats`.
    pub fn name(self) -> &'static str {
        match self {
            PixelClass::Silhouette => "silhouette",
            PixelClass::Csg => "csg_edge",
            PixelClass::Hidden => "hidden_crossings",
            PixelClass::Several => "several_edges",
            PixelClass::Shadow => "shadow_edge",
            PixelClass::Small => "small_object",
        }
    }
}

impl std::ops::AddAssign for BeamStats {
    fn add_assign(&mut self, o: BeamStats) {
        for (a, b) in self.regions_per_depth.iter_mut().zip(o.regions_per_depth) {
            *a += b;
        }
        self.uniform += o.uniform;
        self.ambiguous += o.ambiguous;
        self.finest_ambiguous += o.finest_ambiguous;
        self.split_edge += o.split_edge;
        self.split_small += o.split_small;
        self.split_shadow += o.split_shadow;
        self.candidates += o.candidates;
        self.light_beams += o.light_beams;
        self.light_candidates += o.light_candidates;
        self.extra_rays += o.extra_rays;
        self.extra_shadow_rays += o.extra_shadow_rays;
        self.occluded += o.occluded;
        for i in 0..PIXEL_CLASSES {
            self.split_pixels[i] += o.split_pixels[i];
            self.split_pixel_ns[i] += o.split_pixel_ns[i];
        }
        self.coverage_pixels += o.coverage_pixels;
        self.coverage_shadow_pixels += o.coverage_shadow_pixels;
        self.coverage_fallbacks += o.coverage_fallbacks;
        self.coverage_rays += o.coverage_rays;
        self.contrast_stops += o.contrast_stops;
        self.refined += o.refined;
        self.sampled_pixels += o.sampled_pixels;
        self.visibility_floor += o.visibility_floor;
    }
}

impl BeamStats {
    /// All regions visited.
    pub fn regions(&self) -> u64 {
        self.regions_per_depth.iter().sum()
    }
}
