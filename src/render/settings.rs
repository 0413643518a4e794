//! How to render: the look ([`Look`]), the antialiasing ([`Antialias`]) and the rest of
//! [`RenderSettings`], with the limits a render accepts (image side, samples, threads, the
//! finest beam region).

use super::shade::ColorScheme;

/// The largest `N` of `--aa ss:N` (N² samples per pixel).
pub const MAX_SUPERSAMPLE: u32 = 16;

/// The most worker threads a render starts (more is clamped; the command line refuses it).
pub const MAX_THREADS: usize = 256;

/// The largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// The most samples (pixels × samples per pixel) one render may take: 2³⁰, some minutes of
/// work, so that no flag combination turns into an endless run.
pub const MAX_SAMPLES: u64 = 1 << 30;

/// The default finest region: 1/8 pixel (`--aa beam` is `--aa beam:8`), for pixels where
/// something small, thin or shadowed may hide; edge pixels where nothing can are coloured by
/// coverage or sampled inside ([`RenderSettings::beam_samples`]) without subdivision.
pub const DEFAULT_FINEST: u32 = 8;
/// The most rays a side [`RenderSettings::beam_samples`] takes (a refined region then traces
/// `8 × 8` more).
pub const MAX_BEAM_SAMPLES: u32 = 4;
/// The finest region `--aa beam:D` accepts: 1/16 pixel.
pub const MAX_FINEST: u32 = 16;

/// How surfaces are lit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Look {
    /// scadbeam's look (the default): a key light with hard shadows, soft ambient light from
    /// above, so that depth reads at a glance.
    #[default]
    Shaded,
    /// OpenSCAD's preview lighting, `c·(0.2 + |n_eye·normalize(−1,1,1)|)`, no shadows
    /// (`--look openscad`).
    OpenScad,
}

impl Look {
    /// Parses `default`/`shaded` or `openscad`.
    pub fn parse(s: &str) -> Option<Look> {
        match s.to_ascii_lowercase().as_str() {
            "default" | "shaded" | "scadbeam" => Some(Look::Shaded),
            "openscad" => Some(Look::OpenScad),
            _ => None,
        }
    }
}

/// Antialiasing: the beam tracer (the default) and the baselines it is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Antialias {
    /// One ray through each pixel centre (`--aa none`).
    None,
    /// N×N stratified samples per pixel, one in each cell of an N×N grid at a position that is
    /// a pure function of the pixel and the sample index (`--aa ss:N`).
    Supersample(u32),
    /// The beam tracer (`--aa beam`, `--aa beam:D`): image regions are split until uniform,
    /// down to regions `1/D` pixel wide (`D` a power of two from 1 to
    /// [`MAX_FINEST`]; default [`DEFAULT_FINEST`]).
    Beam(u32),
}

impl Default for Antialias {
    fn default() -> Antialias {
        Antialias::Beam(DEFAULT_FINEST)
    }
}

impl Antialias {
    /// Parses `none`, `ss:N` (1 ≤ N ≤ [`MAX_SUPERSAMPLE`]), `beam`, `beam:D` or `beam:1/D`
    /// (D a power of two up to [`MAX_FINEST`]).
    pub fn parse(s: &str) -> Result<Antialias, String> {
        let s = s.trim().to_ascii_lowercase();
        if s == "none" {
            return Ok(Antialias::None);
        }
        if s == "beam" {
            return Ok(Antialias::Beam(DEFAULT_FINEST));
        }
        if let Some(d) = s.strip_prefix("beam:") {
            let d = d.strip_prefix("1/").unwrap_or(d);
            return match d.parse::<u32>() {
                Ok(d) if (1..=MAX_FINEST).contains(&d) && d.is_power_of_two() => {
                    Ok(Antialias::Beam(d))
                }
                _ => Err(format!(
                    "`beam:{d}`: the finest region is 1/D pixel, D a power of two from 1 to {MAX_FINEST}"
                )),
            };
        }
        if let Some(n) = s.strip_prefix("ss:") {
            return match n.parse::<u32>() {
                Ok(n) if (1..=MAX_SUPERSAMPLE).contains(&n) => Ok(Antialias::Supersample(n)),
                _ => Err(format!(
                    "`ss:{n}`: N must be a whole number from 1 to {MAX_SUPERSAMPLE}"
                )),
            };
        }
        Err(format!(
            "unknown antialiasing `{s}` (expected `beam`, `beam:D`, `none` or `ss:N`)"
        ))
    }

    /// Samples per pixel, for the limit on a render's work ([`MAX_SAMPLES`]): the beam
    /// tracer counts as 4 (it traces about one ray per pixel plus its subdivision; its worst
    /// case, every region split to the finest level, is bounded by the lattice of `(D·w + 1) ×
    /// (D·h + 1)` corner rays).
    pub fn samples(self) -> u32 {
        match self {
            Antialias::None => 1,
            Antialias::Supersample(n) => n * n,
            Antialias::Beam(_) => 4,
        }
    }
}

/// How to render (independent of how the model was evaluated and of the camera).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// The lighting.
    pub look: Look,
    /// Antialiasing.
    pub aa: Antialias,
    /// Shadow rays towards the key light ([`Look::Shaded`] only).
    pub shadows: bool,
    /// The colours.
    pub scheme: ColorScheme,
    /// A transparent background (RGBA output) instead of the scheme's.
    pub transparent: bool,
    /// Worker threads; `0` means one per core; at most [`MAX_THREADS`].
    pub threads: usize,
    /// The beam tracer drops candidates wholly behind the opaque face all four corners of a
    /// region see (issue 5 (b)); `false` measures what that saves.
    pub beam_occlusion: bool,
    /// The beam tracer colours a pixel that shows one simple edge between two wide surfaces
    /// by the area each covers, found by bisection on its sides (issue 19), instead of
    /// subdividing it; `false` measures what that saves.
    pub beam_coverage: bool,
    /// The beam tracer's contrast stop (issue 19, after Mitchell), in 8-bit levels: a
    /// sub-pixel region split for an edge or a shadow, whose candidates and casters are all
    /// wide, is coloured from its corners when the spread of their colours times its share of
    /// the pixel is at most this many levels; `0` turns it off. Never for a small object.
    pub beam_contrast: f64,
    /// The beam tracer's samples inside an ambiguous finest region (issue 19): `n × n` rays
    /// at the centres of an `n × n` grid over the region, averaged with its corners' mean
    /// (weighted as one sample) instead of its corners alone; `0` colours it from its corners
    /// (the paper's §2.4). A small object a sample sees is in that mean; one none sees is
    /// still found by a ray aimed at it.
    pub beam_samples: u32,
    /// With [`RenderSettings::beam_samples`]: when the colours of a region's corners and
    /// samples spread over more than this many 8-bit levels, `2n × 2n` more rays (the centres
    /// of a grid twice as fine) join them; `0` never.
    pub beam_refine: f64,
    /// Supersampling's jitter seed: `0` is the pattern every `ss:N` image is drawn with;
    /// another seed draws other sample positions (the benchmark measures a reference's own
    /// noise with a second seed).
    pub ss_seed: u64,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            look: Look::Shaded,
            aa: Antialias::default(),
            shadows: true,
            scheme: ColorScheme::CORNFIELD,
            transparent: false,
            threads: 0,
            beam_occlusion: true,
            beam_coverage: true,
            beam_contrast: 1.0,
            beam_samples: 2,
            beam_refine: 48.0,
            ss_seed: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_aa() {
        assert_eq!(Antialias::parse("none"), Ok(Antialias::None));
        assert_eq!(Antialias::parse("ss:4"), Ok(Antialias::Supersample(4)));
        assert!(Antialias::parse("ss:0").is_err());
        assert!(Antialias::parse("ss:17").is_err());
        assert_eq!(Antialias::parse("beam"), Ok(Antialias::Beam(8)));
        assert_eq!(Antialias::parse("beam:4"), Ok(Antialias::Beam(4)));
        assert_eq!(Antialias::parse("beam:1/16"), Ok(Antialias::Beam(16)));
        assert!(Antialias::parse("beam:3").is_err());
        assert!(Antialias::parse("beam:32").is_err());
        assert!(Antialias::parse("beam:0").is_err());
    }
}
