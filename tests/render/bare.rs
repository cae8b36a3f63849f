//! A frame of nothing through the frame driver: an empty world with every effect that
//! draws without a scene off, so the image is the clear colour and what a test lays
//! over it (an overlay, an edited tone-mapping shader).

use vidda::frame::Offscreen;
use vidda::game::{Game, Settings};
use vidda::render::Gpu;

/// `settings` with the sky, clouds, cloud shadows, bloom, shadows and dither off.
pub(crate) fn bare_settings(settings: Settings) -> Settings {
    Settings {
        skybox: false,
        clouds: false,
        cloud_shadows: false,
        bloom: false,
        shadows: false,
        dither: false,
        ..settings
    }
}

/// The frame driver over an empty world with [`bare_settings`], drawing `size`.
pub(crate) fn bare(gpu: &Gpu, size: (u32, u32)) -> Offscreen {
    let game = Game::new(bare_settings(Settings::default()));
    Offscreen::with_game(gpu, game, size).expect("the passes build")
}
