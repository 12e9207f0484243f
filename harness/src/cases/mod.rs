//! The case registry, in the order `harness list` prints it. A case with a
//! [`crate::report::ReportSpec`] is registered as `case().with_report(SPEC)`.

use crate::case::Case;

pub mod circle_curvature;
pub mod conduction_flux;
pub mod conduction_gaussian;
pub mod dam_break;
pub mod droplet_collision;
pub mod droplet_drift;
pub mod hydrostatic;
pub mod lpbf;
pub mod marangoni_layer;
pub mod moving_source;
pub mod process_map;
pub mod shifting_stress;
pub mod square_droplet;
pub mod stefan_melting;
pub mod stress;
pub mod surface_gradient;
pub mod texturing;

/// Every case.
pub fn registry() -> Vec<&'static dyn Case> {
    fn leak<C: Case + 'static>(c: C) -> &'static dyn Case {
        Box::leak(Box::new(c))
    }
    use std::sync::OnceLock;
    static REGISTRY: OnceLock<Vec<&'static dyn Case>> = OnceLock::new();
    REGISTRY
        .get_or_init(|| {
            vec![
                leak(hydrostatic::case().with_report(hydrostatic::REPORT)),
                leak(dam_break::case().with_report(dam_break::REPORT)),
                leak(
                    circle_curvature::case().with_report(crate::report::presets::CIRCLE_CURVATURE),
                ),
                leak(square_droplet::case().with_report(crate::report::presets::SQUARE_DROPLET)),
                leak(droplet_collision::case()),
                leak(droplet_drift::case().with_report(droplet_drift::REPORT)),
                leak(shifting_stress::case()),
                leak(surface_gradient::linear_case().with_report(crate::report::presets::GRADIENT)),
                leak(
                    surface_gradient::gaussian_case().with_report(crate::report::presets::GRADIENT),
                ),
                leak(
                    surface_gradient::surface_gaussian_case()
                        .with_report(crate::report::presets::GRADIENT),
                ),
                leak(marangoni_layer::case()),
                leak(conduction_gaussian::case().with_report(conduction_gaussian::REPORT)),
                leak(conduction_flux::case().with_report(conduction_flux::REPORT)),
                leak(stefan_melting::case().with_report(stefan_melting::REPORT)),
                leak(moving_source::case().with_report(moving_source::REPORT)),
                leak(texturing::case().with_report(texturing::REPORT)),
                leak(lpbf::case()),
                leak(process_map::case()),
                leak(stress::collision_fast_case()),
                leak(stress::sigma_case()),
                leak(stress::low_viscosity_case()),
                leak(stress::droplet_fine_case()),
                leak(stress::ellipse_case()),
                leak(stress::ellipse_bounded_case()),
                leak(stress::texturing_2x_case()),
                leak(stress::lpbf_300w_case()),
            ]
        })
        .clone()
}
