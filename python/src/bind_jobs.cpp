// Bindings of the application layer's jobs: the calibrate request (with the data-set and fit
// options it holds) as classes with read/write fields and the library's defaults, the outcome,
// and the job on a file, on numpy arrays read in place, on a Dataset, and through partial sums
// (magcal.dask). Python builds a request and translates the outcome; every rule is the job's.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "array_view.h"
#include "bindings.h"
#include "magcal/c/magcal_corrector.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/io/flight_log.h"
#include "magcal/workflow/calibrate/calibrate_job.h"
#include "magcal/workflow/export/export_calibration.h"
#include "magcal/workflow/file/calibration_json.h"
#include "progress.h"

namespace magcal::python {

namespace wf = magcal::workflow;

namespace {

template <class T>
void Field(py::class_<wf::DatasetOptions>& c, const char* name, T wf::DatasetOptions::*f,
           const char* doc) {
  c.def_readwrite(name, f, doc);
}

void BindDatasetOptions(py::module_& m) {
  using O = wf::DatasetOptions;
  py::class_<O> c(m, "DatasetOptions",
                  "How to read a data set (the flags of `magcal calibrate`, same names with '_'); "
                  "defaults as the CLI's. See docs/cli.md.");
  c.def(py::init<>());
  Field(c, "field_columns", &O::field_columns, "field columns x,y,z ([] detects bx,by,bz, ...)");
  Field(c, "units", &O::units, "field unit nT, uT, mG, G, counts ('' = from the names, else nT)");
  Field(c, "counts_scale_nT", &O::counts_scale_nT, "nT per count, with units 'counts'");
  Field(c, "check_units", &O::check_units,
        "refuse a median |B| or reference outside the Earth's range (True)");
  Field(c, "time_column", &O::time_column, "time column ('' detects)");
  Field(c, "time_units", &O::time_units, "s, ms, us, ns ('' = from the name)");
  Field(c, "time_offset", &O::time_offset, "UTC of time zero of relative times");
  Field(c, "aux_columns", &O::aux_columns, "telemetry channels by name");
  Field(c, "aux_units", &O::aux_units, "their units ([] = from the names)");
  Field(c, "telemetry_file", &O::telemetry_file, "second CSV of channels, merged by time");
  Field(c, "telemetry_time_column", &O::telemetry_time_column, "its time column ('' detects)");
  Field(c, "max_gap_s", &O::max_gap_s, "largest telemetry gap interpolated (s; 0 = 3 x spacing)");
  Field(c, "skip_bad_rows", &O::skip_bad_rows, "skip rows with a bad cell instead of refusing");
  c.def_property(
      "reference", [](const O& o) { return std::string(wf::ToString(o.reference)); },
      [](O& o, const std::string& s) { o.reference = wf::ParseReferenceSource(s, "reference"); },
      "none, column, constant, unknown-constant or model");
  Field(c, "ref_column", &O::ref_column, "reference |B| column (unit from its suffix)");
  Field(c, "ref_constant_nT", &O::ref_constant_nT, "reference |B| constant (nT)");
  Field(c, "ref_model", &O::ref_model, "igrf, wmm or a coefficient file");
  Field(c, "tle_file", &O::tle_file, "TLE file for SGP4 positions");
  Field(c, "tle_satellite", &O::tle_satellite, "satellite of a multi-satellite TLE file");
  Field(c, "tle_max_age_days", &O::tle_max_age_days, "refuse a TLE older than this (14)");
  Field(c, "position_columns", &O::position_columns, "lat,lon,alt or ECEF x,y,z ([] detects)");
  Field(c, "position_units", &O::position_units, "deg,m / km / ... ('' = from the names)");
  Field(c, "log_topic", &O::log_topic, "flight log magnetometer topic ('' = default)");
  Field(c, "log_instance", &O::log_instance, "flight log magnetometer instance (0)");
  Field(c, "log_as_logged", &O::log_as_logged, "ArduPilot: keep MAG as logged");
  Field(c, "attitude_columns", &O::attitude_columns, "four quaternion columns (vector fit)");
  Field(c, "attitude_convention", &O::attitude_convention, "attitude.h convention ('' = PX4's)");
  Field(c, "attitude_frame", &O::attitude_frame, "ned, ecef or teme");
  Field(c, "compute_checksum", &O::compute_checksum, "record the data file's SHA-256 (True)");
  c.def("is_valid", [](const O& o) {
    std::string why;
    const bool ok = o.IsValid(&why);
    return py::make_tuple(ok, why);
  });
}

void BindRequest(py::module_& m) {
  using R = wf::CalibrateRequest;
  py::class_<R>(m, "CalibrateRequest",
                "What the calibrate job needs besides the samples (calibrate_request.h): the "
                "data-set options, the level, the fit options with the model terms, a staged "
                "fit, bins, the vector fit. validate() raises ValueError naming the option.")
      .def(py::init<>())
      .def_readwrite("input", &R::input, "data file (CSV or flight log); '' for samples in memory")
      .def_readwrite("data", &R::data, "DatasetOptions")
      .def_readwrite("level", &R::level,
                     "bias, bias-scale, constant, full or all ('' = full with channels, else "
                     "constant)")
      .def_readwrite("fit", &R::fit, "FitOptions (level, reference and staging set by the job)")
      .def_readwrite("prior", &R::prior, "prior calibration file ('' = none)")
      .def_readwrite("prior_calibration", &R::prior_calibration,
                     "prior CalibrationFile in memory (None = none)")
      .def_readwrite("fix", &R::fix, "held parameters: groups or NAME[=VALUE], as --fix")
      .def_readwrite("bins", &R::bins, "day, week, month or a number of days ('' = none)")
      .def_readwrite("bin_column", &R::bin_column, "bins by the values of this column")
      .def_readwrite("per_bin", &R::per_bin, "groups fitted per bin ('bias')")
      .def_readwrite("bin_values", &R::bin_values, "bin values, one per sample (None = none)")
      .def_readwrite("bin_min_samples_per_parameter", &R::bin_min_samples_per_parameter, "(5)")
      .def_readwrite("vector", &R::vector, "attitude-aided vector fit (False)")
      .def_readwrite("correct_noise_bias", &R::correct_noise_bias,
                     "remove the magnitude fit's noise bias when it matters (True)")
      .def_readwrite("vector_mismatch_ratio", &R::vector_mismatch_ratio, "(10)")
      .def_readwrite("vector_noise_ratio", &R::vector_noise_ratio, "(3)")
      .def("validate", &R::Validate);
}

void BindOutcome(py::module_& m) {
  using O = wf::CalibrateOutcome;
  py::class_<O>(m, "CalibrateOutcome",
                "What the calibrate job returns (calibrate_job.h): the calibration file with "
                "every level, the summary text, warnings and notes, usable or refused with the "
                "reason. Attributes of the selected level (model, sigma, status, diagnostics, "
                "...) are read through it.")
      .def(py::init<>())
      .def_readwrite("file", &O::file)
      .def_readwrite("summary", &O::summary)
      .def_readwrite("warnings", &O::warnings)
      .def_readwrite("notes", &O::notes)
      .def_readwrite("usable", &O::usable, "some level is usable (else `refusal` says why)")
      .def_readwrite("refusal", &O::refusal)
      .def_property_readonly(
          "levels", [](const O& o) { return o.file.levels; }, "every fitted level (FitResult)")
      .def_property_readonly(
          "selected", [](const O& o) { return o.file.Selected(); }, "the selected FitResult")
      .def_property_readonly("selected_index", [](const O& o) { return o.file.selected; })
      .def_readwrite("vector_levels", &O::vector_levels,
                     "each level's VectorFitResult (a vector fit; else [])")
      .def_property_readonly(
          "vector",
          [](const O& o) -> py::object {
            if (o.vector_levels.empty()) return py::none();
            return py::cast(o.vector_levels[static_cast<std::size_t>(o.file.selected)]);
          },
          "the selected level's VectorFitResult (misalignment_deg, covariance_with_rotation, "
          "the scalar start), or None")
      .def_readwrite("binned", &O::binned,
                     "the BinnedFitResult of a binned fit (bins, bin_parameters, bin_sigma), or "
                     "None")
      .def("__repr__", [](const O& o) {
        const FitResult& s = o.file.Selected();
        return "<magcal.CalibrateOutcome " + std::to_string(o.file.levels.size()) +
               " level(s), selected " + std::string(ToString(s.level)) + " " +
               std::string(ToString(s.summary.status)) + (o.usable ? "" : ", refused") + ">";
      });
}

/// Runs `job` with the progress callback set on the request and the GIL released.
template <class Job>
wf::CalibrateOutcome Run(wf::CalibrateRequest request, const py::object& progress, Job job) {
  PythonProgress report(progress);
  request.fit.progress = report.Callback();
  request.data.progress = request.fit.progress;
  wf::CalibrateOutcome out;
  {
    py::gil_scoped_release release;
    out = job(request);
  }
  report.Rethrow();
  return out;
}

wf::CalibrationMetadata MetaOf(const std::string& source, const std::string& reference_source,
                               const std::vector<std::string>& channels) {
  wf::CalibrationMetadata meta;
  meta.input_file = source;
  meta.reference_source = wf::ParseReferenceSource(reference_source, "reference_source");
  meta.channel_names = channels;
  meta.channel_units.assign(channels.size(), "");
  return meta;
}

}  // namespace

void BindJobs(py::module_& m) {
  BindDatasetOptions(m);
  BindRequest(m);
  BindOutcome(m);
  m.def(
      "run_calibrate",
      [](const wf::CalibrateRequest& request, const py::object& progress) {
        return Run(request, progress,
                   [](const wf::CalibrateRequest& r) { return wf::RunCalibrate(r); });
      },
      py::arg("request"), py::arg("progress") = py::none(),
      "The calibrate job on request.input (a CSV or a flight log), as `magcal calibrate`.");
  m.def(
      "run_calibrate_arrays",
      [](const wf::CalibrateRequest& request, const py::object& raw_nT, const py::object& channels,
         std::vector<std::string> channel_names, const py::object& reference_nT,
         const py::object& time_s, std::string source, const std::string& reference_source,
         const py::object& progress) {
        const wf::CalibrationMetadata meta = MetaOf(source, reference_source, channel_names);
        const ArrayDataset arrays(raw_nT, channels, std::move(channel_names), reference_nT, time_s,
                                  std::move(source));
        return Run(request, progress, [&](const wf::CalibrateRequest& r) {
          return wf::RunCalibrate(r, arrays.View(), meta);
        });
      },
      py::arg("request"), py::arg("raw_nT"), py::arg("channels"), py::arg("channel_names"),
      py::arg("reference_nT"), py::arg("time_s"), py::arg("source"), py::arg("reference_source"),
      py::arg("progress") = py::none(),
      "The calibrate job on numpy arrays read in place (DatasetView; see calibrate_arrays).");
  m.def(
      "run_calibrate_dataset",
      [](const wf::CalibrateRequest& request, const Dataset& data,
         const std::string& reference_source, const std::optional<Array>& attitude,
         const std::string& convention, const std::optional<Array>& b_ref_nT,
         const std::string& frame, const py::object& progress) {
        wf::LoadedDataset loaded;
        loaded.data = data;
        loaded.meta = MetaOf(data.source, reference_source, data.aux_names);
        if (attitude && b_ref_nT) {
          loaded.attitude = MakeAttitude(*attitude, convention, *b_ref_nT, frame);
        }
        return Run(request, progress, [&](const wf::CalibrateRequest& r) {
          return wf::RunCalibrate(r, std::move(loaded));
        });
      },
      py::arg("request"), py::arg("data"), py::arg("reference_source"),
      py::arg("attitude") = py::none(), py::arg("convention") = "",
      py::arg("b_ref_nT") = py::none(), py::arg("frame") = "ned", py::arg("progress") = py::none(),
      "The calibrate job on a Dataset (copied), with the attitude for the vector fit.");
  m.def(
      "run_calibrate_sums",
      [](const wf::CalibrateRequest& request, const SumFunction& sums,
         const std::vector<std::string>& channel_names, const std::string& reference_source) {
        const wf::CalibrationMetadata meta =
            MetaOf("<partitions>", reference_source, channel_names);
        py::gil_scoped_release release;  // `sums` takes the GIL back while it runs
        return wf::RunCalibrateFromSums(request, sums, meta);
      },
      py::arg("request"), py::arg("sums"), py::arg("channel_names"), py::arg("reference_source"),
      "The calibrate job through partial sums (`sums(SumRequest) -> PartialSums`, e.g. a Dask "
      "map and tree reduction): the same outcome as in memory, to rounding.");
  py::list levels;
  for (ModelLevel l : kModelLevels) levels.append(std::string(ToString(l)));
  m.attr("MODEL_LEVELS") = py::tuple(levels);
  m.attr("MAX_CORRECTOR_CHANNELS") = MAGCAL_C_MAX_CHANNELS;
  m.def("truth_file", &wf::MakeTruthFile, py::arg("model"), py::arg("channels"),
        py::arg("channel_units"),
        "A calibration file of one known model (level full, zero σ), e.g. a prior.");
  m.def(
      "run_export",
      [](const wf::CalibrationFile& cal, const std::string& format, const std::string& level,
         const std::string& symbol_prefix, const std::optional<int>& instance,
         const std::string& compensation_channel, const std::string& compensation_type,
         const std::string& compensation_unit, int px4_battery_instance, const std::string& source,
         const std::string& log) {
        wf::ExportRequest r;
        r.format = ParseExportFormat(format);
        r.level = level;
        r.options.symbol_prefix = symbol_prefix;
        r.instance_given = instance.has_value();
        r.options.instance = instance.value_or(0);
        r.options.compensation_channel = compensation_channel;
        r.compensation_type_given = !compensation_type.empty();
        if (r.compensation_type_given) {
          r.options.compensation_type = ParseCompensationType(compensation_type);
        }
        r.compensation_unit = compensation_unit;
        r.options.px4_battery_instance = px4_battery_instance;
        r.options.source = source;
        std::string why;
        if (!r.options.IsValid(&why)) throw InputError("export options: " + why);
        std::optional<io::FlightLog> flight;
        if (!log.empty()) flight = io::ReadFlightLog(log);
        const wf::ExportOutcome out = wf::RunExport(cal, r, flight ? &*flight : nullptr);
        return py::make_tuple(out.text, out.warnings);
      },
      py::arg("calibration"), py::arg("format"), py::arg("level") = "",
      py::arg("symbol_prefix") = "magcal_cal", py::arg("instance") = py::none(),
      py::arg("compensation_channel") = "", py::arg("compensation_type") = "",
      py::arg("compensation_unit") = "", py::arg("px4_battery_instance") = 0,
      py::arg("source") = "", py::arg("log") = "",
      "The export job (`magcal export`): (text, warnings).");
  m.def(
      "choose_reference",
      [](wf::DatasetOptions& options, const std::string& column, double constant_nT, bool unknown,
         const std::string& model) {
        wf::ChooseReference(column, constant_nT, unknown, model, /*required=*/true, &options);
      },
      py::arg("options"), py::arg("ref_column"), py::arg("ref_constant_nT"), py::arg("ref_unknown"),
      py::arg("ref_model"),
      "Sets options.reference from exactly one of the four (the CLI's --ref-* switch).");
  m.def(
      "default_level", [](int k) { return std::string(ToString(DefaultLevel(k))); },
      py::arg("num_channels"), "full with channels, else constant: the default level.");
}

}  // namespace magcal::python
