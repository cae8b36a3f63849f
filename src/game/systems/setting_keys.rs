//! The seed's setting keys: Q/E lower and raise exposure, 1/2 the cloud range, in
//! multiplicative steps.

use bevy_ecs::prelude::*;

use crate::game::input::{Input, Key};
use crate::game::settings::Settings;

/// Smallest exposure E raises from, so E works again after Q reached (near) zero.
const MIN_RAISED_EXPOSURE: f32 = 0.01;
/// Smallest cloud range (m) key 2 raises from.
const MIN_RAISED_CLOUD_RANGE: f32 = 10.0;

/// `value` after `net` steps of `factor` (negative: down), never below 0 nor above
/// `max`; a raise starts from at least `floor` so it works again after reaching 0.
fn stepped(value: f32, net: i32, factor: f32, floor: f32, max: f32) -> f32 {
    let scaled = value * factor.powi(net.clamp(-1000, 1000));
    let raised = if net > 0 { scaled.max(floor) } else { scaled };
    raised.clamp(0.0, max)
}

/// Applies Q/E presses to `Settings::exposure` (every press counts, even several in
/// one frame), clamped to its valid range.
pub fn adjust_exposure(input: Res<Input>, mut settings: ResMut<Settings>) {
    let net = input.presses(Key::E) as i32 - input.presses(Key::Q) as i32;
    if net == 0 {
        return;
    }
    let max = Settings::range_of("exposure").map_or(100.0, |(_, max)| max);
    let (value, step) = (settings.exposure, settings.exposure_step);
    settings.exposure = stepped(value, net, step, MIN_RAISED_EXPOSURE, max);
}

/// Applies 1/2 presses to `Settings::cloud_range`, like Q/E for exposure.
pub fn adjust_cloud_range(input: Res<Input>, mut settings: ResMut<Settings>) {
    let net = input.presses(Key::Digit2) as i32 - input.presses(Key::Digit1) as i32;
    if net == 0 {
        return;
    }
    let max = Settings::range_of("cloud_range").map_or(50_000.0, |(_, max)| max);
    let (value, step) = (settings.cloud_range, settings.cloud_range_step);
    settings.cloud_range = stepped(value, net, step, MIN_RAISED_CLOUD_RANGE, max);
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
        world.run_system_once(adjust_cloud_range).unwrap();
        world.resource_mut::<Input>().clear_frame_events();
        world.resource::<Settings>().exposure
    }

    #[test]
    fn keys_1_and_2_step_the_cloud_range_and_clamp() {
        let mut world = World::default();
        world.insert_resource(Input::default());
        world.insert_resource(Settings::default());
        let range = |w: &World| w.resource::<Settings>().cloud_range;
        press(&mut world, Key::Digit2);
        assert!((range(&world) - 5000.0).abs() < 1e-2, "4000 · 1.25");
        press(&mut world, Key::Digit1);
        assert!((range(&world) - 4000.0).abs() < 1e-2);
        assert_eq!(
            world.resource::<Settings>().exposure,
            1.0,
            "exposure untouched"
        );
        for _ in 0..500 {
            press(&mut world, Key::Digit1);
        }
        assert!(
            range(&world) >= 0.0 && range(&world) < 1e-3,
            "down to no clouds"
        );
        press(&mut world, Key::Digit2);
        assert_eq!(
            range(&world),
            MIN_RAISED_CLOUD_RANGE,
            "2 recovers from zero"
        );
        for _ in 0..500 {
            press(&mut world, Key::Digit2);
        }
        assert_eq!(range(&world), 50_000.0, "clamped at the top");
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
