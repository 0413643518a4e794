//! `--stats FILE.json`: what a render did (rays, primitives, the beam tracer's regions) and the
//! seconds each stage took.

use scadbeam::pipeline::Ready;
use scadbeam::render::{Antialias, Image, PixelClass, RenderSettings, RenderStats};

use super::args::Cli;

/// The statistics of one render as pretty JSON, ending in a newline.
pub fn to_json(
    cli: &Cli,
    settings: &RenderSettings,
    ready: &Ready,
    image: &Image,
    stats: &RenderStats,
    t_encode: f64,
) -> String {
    let t = ready.timings();
    let (t_parse, t_eval, t_prepare, t_render) = (t.load, t.eval + t.lower, t.prepare, t.render);
    let pixels = u64::from(image.width) * u64::from(image.height);
    let seconds = serde_json::json!({
        "parse": t_parse,
        "eval": t_eval,
        "prepare": t_prepare,
        "render": t_render,
        "encode": t_encode,
    });
    let mut json = serde_json::json!({
        "width": image.width,
        "height": image.height,
        "primary_rays": stats.primary_rays,
        "shadow_rays": stats.shadow_rays,
        "rays_per_pixel": stats.primary_rays as f64 / pixels as f64,
        "shadow_rays_per_pixel": stats.shadow_rays as f64 / pixels as f64,
        "all_rays_per_pixel": (stats.primary_rays + stats.shadow_rays) as f64 / pixels as f64,
        "primitives": ready.prepared().leaf_count(),
        "parse": t_parse,
        "eval": t_eval,
        "prepare": t_prepare,
        "render": t_render,
        "seconds": seconds,
        "threads": if cli.threads == 0 { rayon::current_num_threads() } else { cli.threads },
        "look": cli.look.to_ascii_lowercase(),
        "aa": cli.aa.to_ascii_lowercase(),
    });
    if matches!(settings.aa, Antialias::Beam(_)) {
        let b = &stats.beam;
        let regions = b.regions().max(1) as f64;
        json["beam"] = serde_json::json!({
            "regions": b.regions(),
            "regions_per_depth": b.regions_per_depth.to_vec(),
            "uniform": b.uniform,
            "ambiguous": b.ambiguous,
            "finest_ambiguous": b.finest_ambiguous,
            "split_edge": b.split_edge,
            "split_small_object": b.split_small,
            "split_shadow": b.split_shadow,
            "candidates_per_beam": b.candidates as f64 / regions,
            "light_beams": b.light_beams,
            "candidates_per_light_beam": b.light_candidates as f64 / (b.light_beams.max(1) as f64),
            "extra_rays": b.extra_rays,
            "extra_shadow_rays": b.extra_shadow_rays,
            "occluded_candidates": b.occluded,
            "occlusion": settings.beam_occlusion,
            "coverage": settings.beam_coverage,
            "coverage_pixels": b.coverage_pixels,
            "coverage_shadow_pixels": b.coverage_shadow_pixels,
            "coverage_fallbacks": b.coverage_fallbacks,
            "coverage_rays": b.coverage_rays,
            "contrast": settings.beam_contrast,
            "contrast_stops": b.contrast_stops,
            "samples": settings.beam_samples,
            "refine": settings.beam_refine,
            "refined": b.refined,
            "sampled_pixels": b.sampled_pixels,
            "visibility_floor": b.visibility_floor,
        });
        let mut census = serde_json::Map::new();
        for class in PixelClass::ALL {
            let i = class as usize;
            census.insert(
                class.name().to_string(),
                serde_json::json!({
                    "pixels": b.split_pixels[i],
                    "seconds": b.split_pixel_ns[i] as f64 * 1e-9,
                }),
            );
        }
        json["beam"]["split_pixels"] = serde_json::Value::Object(census);
    }
    let mut text = serde_json::to_string_pretty(&json).unwrap_or_default();
    text.push('\n');
    text
}
