//! Exposure keys: Q lowers, E raises, in multiplicative steps (as in the seed).

use bevy_ecs::prelude::*;

use crate::game::input::{Input, Key};
use crate::game::settings::Settings;

/// Smallest exposure E raises from, so E works again after Q reached (near) zero.
const MIN_RAISED_EXPOSURE: f32 = 0.01;

/// Applies Q/E presses to `Settings::exposure` (every press counts, even several in
/// one frame), clamped to its valid range.
pub fn adjust_exposure(input: Res<Input>, mut settings: ResMut<Settings>) {
    let net = input.presses(Key::E) as i32 - input.presses(Key::Q) as i32;
    if net == 0 {
        return;
    }
    let max = Settings::range_of("exposure").map_or(100.0, |(_, max)| max);
    let factor = settings.exposure_step.powi(net.clamp(-1000, 1000));
    let exposure = if net > 0 {
        (settings.exposure * factor).max(MIN_RAISED_EXPOSURE)
    } else {
        settings.exposure * factor
    };
    settings.exposure = exposure.clamp(0.0, max);
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_ecs::system::RunSystemOnce;

    fn press(world: &mut World, key: Key) -> f32 {
        {
            let mut input = world.resource_mut::<Input>();
            input.press(key);
            input.release(key);
        }
        world.run_system_once(adjust_exposure).unwrap();
        world.resource_mut::<Input>().clear_frame_events();
        world.resource::<Settings>().exposure
    }

    #[test]
    fn taps_within_one_frame_all_count() {
        let mut world = World::default();
        world.insert_resource(Input::default());
        world.insert_resource(Settings::default());
        {
            let mut input = world.resource_mut::<Input>();
            for _ in 0..2 {
                input.press(Key::E);
                input.release(Key::E);
            }
        }
        world.run_system_once(adjust_exposure).unwrap();
        let e = world.resource::<Settings>().exposure;
        assert!((e - 1.21).abs() < 1e-5, "two presses: 1.1² = 1.21, got {e}");
    }

    #[test]
    fn q_and_e_step_multiplicatively_and_clamp() {
        let mut world = World::default();
        world.insert_resource(Input::default());
        world.insert_resource(Settings::default());
        assert!((press(&mut world, Key::E) - 1.1).abs() < 1e-6);
        assert!((press(&mut world, Key::Q) - 1.0).abs() < 1e-6);
        for _ in 0..2000 {
            press(&mut world, Key::Q);
        }
        let low = world.resource::<Settings>().exposure;
        assert!(low >= 0.0, "never negative");
        assert!(
            press(&mut world, Key::E) >= MIN_RAISED_EXPOSURE,
            "E recovers from zero"
        );
        for _ in 0..2000 {
            press(&mut world, Key::E);
        }
        assert_eq!(
            world.resource::<Settings>().exposure,
            100.0,
            "clamped at the top"
        );
    }
}
