//! Dynamic bodies, stepped by rapier at the motion's step: kinematic bodies follow their
//! prescribed motions and drive what hangs on them; dynamic bodies move under gravity, their
//! hinges' springs and dampers, and contact with the terrain. Rapier runs on one thread, once
//! per run, before any droplet flies, so the tracks do not depend on the thread count.

use super::{BodyKind, Motion};
use crate::physics::STANDARD_GRAVITY_M_S2;
use parry3d_f64::math::Pose;
use rapier3d_f64::prelude::*;

/// Every body's pose at each of `samples` steps from time zero.
pub(super) fn step(motion: &Motion, samples: usize) -> Vec<Vec<Pose>> {
    let mut world = PhysicsWorld::new();
    // The droplets' gravity term uses the same.
    world.gravity = Vector::new(0.0, 0.0, -STANDARD_GRAVITY_M_S2);
    world.integration_parameters.dt = motion.step_s;
    let handles: Vec<RigidBodyHandle> = motion
        .bodies
        .iter()
        .map(|b| {
            let builder = match &b.kind {
                BodyKind::Fixed => RigidBodyBuilder::fixed(),
                BodyKind::Kinematic(_) => RigidBodyBuilder::kinematic_position_based(),
                BodyKind::Dynamic(_) => RigidBodyBuilder::dynamic().can_sleep(false),
            };
            let handle = world.insert_body(builder.pose(b.start));
            if let BodyKind::Dynamic(d) = &b.kind {
                let volume: f64 = d.boxes.iter().map(|c| c.size_m.element_product()).sum();
                for c in &d.boxes {
                    let half = 0.5 * c.size_m;
                    let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
                        .translation(c.center_m)
                        .density(d.mass_kg / volume);
                    world.insert_collider(collider, Some(handle));
                }
            }
            handle
        })
        .collect();
    if let Some(terrain) = &motion.terrain {
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let collider = ColliderBuilder::new(SharedShape::new(terrain.heightfield().clone()))
            .position(terrain.pose());
        world.insert_collider(collider, Some(ground));
    }
    for (b, body) in motion.bodies.iter().enumerate() {
        let BodyKind::Dynamic(d) = &body.kind else { continue };
        let Some(h) = d.hinge else { continue };
        let parent = &motion.bodies[h.parent as usize];
        let joint = RevoluteJointBuilder::new(parent.start.rotation.inverse() * h.axis)
            .local_anchor1(parent.start.inverse_transform_point(h.anchor_m))
            .local_anchor2(body.start.inverse_transform_point(h.anchor_m))
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, h.stiffness_n_m_per_rad, h.damping_n_m_s_per_rad);
        let mut joint: GenericJoint = joint.build().into();
        joint.set_local_axis2(body.start.rotation.inverse() * h.axis);
        world.insert_impulse_joint(handles[h.parent as usize], handles[b], joint);
    }

    let mut poses: Vec<Vec<Pose>> = motion
        .bodies
        .iter()
        .map(|b| {
            let mut track = Vec::with_capacity(samples);
            track.push(b.start);
            track
        })
        .collect();
    for k in 1..samples {
        let t = k as f64 * motion.step_s;
        for (b, body) in motion.bodies.iter().enumerate() {
            if let BodyKind::Kinematic(p) = &body.kind {
                // Recorded as prescribed, not as rapier rounds it.
                let pose = p.pose_at(&body.start, t, motion.terrain.as_ref());
                world.bodies[handles[b]].set_next_kinematic_position(pose);
                poses[b].push(pose);
            }
        }
        world.step();
        for (b, body) in motion.bodies.iter().enumerate() {
            if !matches!(body.kind, BodyKind::Kinematic(_)) {
                poses[b].push(*world.bodies[handles[b]].position());
            }
        }
    }
    poses
}
