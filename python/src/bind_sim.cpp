// Bindings of the simulator: a RAX-like pass with known truth.
#include "bindings.h"
#include "magcal/sim/simulator.h"

namespace magcal::python {

void BindSim(py::module_& m) {
  using sim::PassConfig;
  using sim::SimulatedPass;
  py::class_<PassConfig>(m, "PassConfig", "Simulation settings (units in the names).")
      .def(py::init<>())
      .def_readwrite("seed", &PassConfig::seed)
      .def_readwrite("start_unix_s", &PassConfig::start_unix_s)
      .def_readwrite("duration_s", &PassConfig::duration_s)
      .def_readwrite("rate_hz", &PassConfig::rate_hz)
      .def_readwrite("tle_line1", &PassConfig::tle_line1)
      .def_readwrite("tle_line2", &PassConfig::tle_line2)
      .def_readwrite("field_model", &PassConfig::field_model)
      .def_readwrite("altitude_km", &PassConfig::altitude_km)
      .def_readwrite("inclination_deg", &PassConfig::inclination_deg)
      .def_readwrite("raan_deg", &PassConfig::raan_deg)
      .def_readwrite("arg_latitude0_deg", &PassConfig::arg_latitude0_deg)
      .def_readwrite("inertia_kg_m2", &PassConfig::inertia_kg_m2)
      .def_readwrite("body_rate0_deg_s", &PassConfig::body_rate0_deg_s)
      .def_readwrite("sun_eci", &PassConfig::sun_eci)
      .def_readwrite("panel_current_max_A", &PassConfig::panel_current_max_A)
      .def_readwrite("panel_current_noise_A", &PassConfig::panel_current_noise_A)
      .def_readwrite("channel_names", &PassConfig::channel_names)
      .def_readwrite("truth", &PassConfig::truth)
      .def_readwrite("noise_nT", &PassConfig::noise_nT)
      .def_readwrite("quantization_nT", &PassConfig::quantization_nT)
      .def_readwrite("time_shift_s", &PassConfig::time_shift_s,
                     "τ (s): the magnetometer sees the currents of t − τ")
      .def_readwrite("temperature_swing_degC", &PassConfig::temperature_swing_degC)
      .def_readwrite("temperature_mean_degC", &PassConfig::temperature_mean_degC)
      .def_readwrite("temperature_period_s", &PassConfig::temperature_period_s)
      .def_readwrite("temperature_scale_per_degC", &PassConfig::temperature_scale_per_degC)
      .def_readwrite("temperature_offset_nT_per_degC", &PassConfig::temperature_offset_nT_per_degC)
      .def_readwrite("temperature_channel_name", &PassConfig::temperature_channel_name)
      .def_readwrite("misalignment_deg", &PassConfig::misalignment_deg,
                     "rotation vector (deg) of R_sensor_from_body")
      .def_readwrite("bias_drift_nT_per_day", &PassConfig::bias_drift_nT_per_day,
                     "bias(t) = truth.bias_nT + drift·(t − start)/86400 (nT/day)")
      .def("is_valid", [](const PassConfig& c) { return c.IsValid(); });

  py::class_<SimulatedPass>(m, "SimulatedPass", "Simulated data and its truth.")
      .def_readonly("data", &SimulatedPass::data)
      .def_readonly("truth", &SimulatedPass::truth)
      .def_property_readonly(
          "b_sensor_nT", [](const SimulatedPass& p) { return ToRows(p.b_sensor_nT); },
          "true field (N, 3) in the sensor frame (nT)")
      .def_property_readonly(
          "r_ecef_km", [](const SimulatedPass& p) { return ToRows(p.r_ecef_km); },
          "positions (N, 3), ECEF (km)")
      .def_property_readonly(
          "b_body_nT", [](const SimulatedPass& p) { return ToRows(p.b_body_nT); },
          "true field (N, 3) in the body (attitude) frame (nT)")
      .def_property_readonly(
          "b_teme_nT", [](const SimulatedPass& p) { return ToRows(p.b_teme_nT); },
          "true field (N, 3) in TEME (nT)")
      .def_property_readonly(
          "q_teme_from_body", [](const SimulatedPass& p) { return ToRows(p.q_teme_from_body); },
          "attitude (N, 4) w, x, y, z (Hamilton, v_teme = q v_body q*)")
      .def_readonly("misalignment_rad", &SimulatedPass::misalignment_rad)
      .def_readonly("time_shift_s", &SimulatedPass::time_shift_s)
      .def_readonly("temperature_scale_per_degC", &SimulatedPass::temperature_scale_per_degC)
      .def_readonly("temperature_reference_degC", &SimulatedPass::temperature_reference_degC)
      .def_readonly("bias_drift_nT_per_day", &SimulatedPass::bias_drift_nT_per_day)
      .def_readonly("in_eclipse", &SimulatedPass::in_eclipse)
      .def_readonly("noise_floor_nT", &SimulatedPass::noise_floor_nT);

  m.def(
      "simulate_pass",
      [](const PassConfig& config) {
        py::gil_scoped_release release;
        return sim::SimulatePass(config);
      },
      py::arg("config"), "Simulates a pass (GIL released).");
  m.def("default_truth", &PassConfig::DefaultTruth);
}

}  // namespace magcal::python
