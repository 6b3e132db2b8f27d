//! Python bindings: every #[pyclass]/#[pyfunction] lives here; nothing else imports pyo3.

mod control;
mod convert;
mod drive;
mod errors;
mod fmu;
mod ident;
mod io;
mod judder;
mod params;
mod plant;
mod sim;
mod timing;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__git_hash__", env!("EMBCORE_GIT_HASH"))?;
    m.add_function(wrap_pyfunction!(params::check_params, m)?)?;
    m.add_function(wrap_pyfunction!(params::parameter_set, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::clamp_force, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::clamp_force_slope, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::motor_angle, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::stiffness_curve, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::stiffness_inverse, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::check_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::static_friction, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::smooth_friction, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::karnopp_friction, m)?)?;
    m.add_function(wrap_pyfunction!(plant::model::brake_torque, m)?)?;
    m.add_function(wrap_pyfunction!(plant::simulate_open_loop, m)?)?;
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<control::controller::PyController>()?;
    m.add_function(wrap_pyfunction!(control::ntoc_controller, m)?)?;
    m.add_function(wrap_pyfunction!(control::pi_controller, m)?)?;
    m.add_function(wrap_pyfunction!(control::toc_controller, m)?)?;
    m.add_function(wrap_pyfunction!(control::switching_curve, m)?)?;
    m.add_function(wrap_pyfunction!(control::fit_switching_polynomial, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::check_mpc_settings, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::mpc_settings_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::nmpc_controller, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::nmpc_solve, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::nmpc_cost, m)?)?;
    m.add_function(wrap_pyfunction!(control::mpc::nmpc::nmpc_solve_batch, m)?)?;
    m.add_class::<sim::PyClosedLoopRun>()?;
    m.add_function(wrap_pyfunction!(io::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(io::recover_log, m)?)?;
    m.add_function(wrap_pyfunction!(io::write_log, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_sensitivities, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_structure, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_design, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_ekf, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_ekf_cost, m)?)?;
    m.add_function(wrap_pyfunction!(control::time_controller_steps, m)?)?;
    m.add_function(wrap_pyfunction!(control::time_optimal::time_optimal_arc, m)?)?;
    m.add_class::<control::mpc::table::PyTableAxis>()?;
    m.add_class::<control::mpc::table::PyTableLayout>()?;
    m.add_class::<control::mpc::table::PyMpcTable>()?;
    m.add_function(wrap_pyfunction!(control::mpc::table::explicit_mpc_controller, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_config, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_variables, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_base_period, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_units, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_library, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_platform, m)?)?;
    m.add_class::<judder::disc::PyDynamometer>()?;
    m.add_class::<judder::corner::PyBrakeCorner>()?;
    m.add_class::<judder::lpv::PyLpvCompensator>()?;
    m.add_class::<judder::afc::PyAfcCompensator>()?;
    m.add_class::<judder::rig::PyJudderRun>()?;
    m.add_function(wrap_pyfunction!(judder::corner::closed_loop_gains, m)?)?;
    m.add_function(wrap_pyfunction!(judder::quarter_vehicle::simulate_vehicle_judder, m)?)?;
    m.add_class::<drive::PyDriveRun>()?;
    Ok(())
}
