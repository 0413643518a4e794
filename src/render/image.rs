//! A rendered image ([`Image`]: straight 8-bit RGBA) and its PNG encoding.

/// A rendered image: straight (not premultiplied) RGBA, row-major from the top-left.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels.
    pub pixels: Vec<[u8; 4]>,
}

impl Image {
    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn get(&self, x: u32, y: u32) -> [u8; 4] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Encodes the image as PNG: RGBA if `alpha`, else RGB (alpha dropped).
    pub fn to_png(&self, alpha: bool) -> Result<Vec<u8>, ::image::ImageError> {
        use ::image::ImageEncoder;
        let mut out = Vec::new();
        let enc = ::image::codecs::png::PngEncoder::new(&mut out);
        if alpha {
            let bytes: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            enc.write_image(
                &bytes,
                self.width,
                self.height,
                ::image::ExtendedColorType::Rgba8,
            )?;
        } else {
            let bytes: Vec<u8> = self
                .pixels
                .iter()
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            enc.write_image(
                &bytes,
                self.width,
                self.height,
                ::image::ExtendedColorType::Rgb8,
            )?;
        }
        Ok(out)
    }
}
