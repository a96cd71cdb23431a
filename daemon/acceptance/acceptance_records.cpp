#include "daemon/acceptance/acceptance_records.hpp"

#include <cctype>

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

json::value text_or_null(const std::string& s) {
  return s.empty() ? json::value(nullptr) : json::value(s);
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

json::object calibration_json(const db::CalibrationRecord& c) {
  return {{"version", c.version},
          {"sensor_serial", c.fields.sensor_serial},
          {"calibrated_on", c.fields.calibrated_on},
          {"due_on", c.fields.due_on},
          {"scale", c.fields.scale},
          {"offset_Nm", c.fields.offset_Nm},
          {"created_at", c.created_at}};
}

json::object joint_json(const db::JointRecord& j,
                        const std::optional<db::CalibrationRecord>& calibration) {
  return {{"serial", j.serial},
          {"variant", j.fields.variant},
          {"profile", j.fields.profile},
          {"firmware_version", j.fields.firmware_version},
          {"created_at", j.created_at},
          {"calibration",
           calibration ? json::value(calibration_json(*calibration)) : json::value(nullptr)}};
}

std::string_view acceptance_state(db::ExperimentStatus status) {
  switch (status) {
    case db::ExperimentStatus::queued:
      return "queued";
    case db::ExperimentStatus::running:
      return "running";
    case db::ExperimentStatus::completed:
    case db::ExperimentStatus::failed:
    case db::ExperimentStatus::tripped:
      return "finished";
    case db::ExperimentStatus::cancelled:
      return "cancelled";
    case db::ExperimentStatus::interrupted:
      return "interrupted";
  }
  return "interrupted";
}

json::value acceptance_verdict(const db::AcceptanceRecord& a) {
  if (!a.verdict.empty()) return json::value(upper(a.verdict));
  if (acceptance_state(a.status) == "finished") return json::value("ERROR");
  return nullptr;
}

json::object acceptance_summary(const db::AcceptanceRecord& a, bool still_running) {
  const bool ending = still_running && db::is_final(a.status);
  return {
      {"id", a.id},
      {"experiment_id", a.experiment_id},
      {"serial", a.submitted.serial},
      {"recipe",
       {{"name", a.submitted.recipe_name},
        {"version", a.submitted.recipe_version},
        {"hash", a.submitted.recipe_hash}}},
      {"calibration_version", a.submitted.calibration_version},
      {"state", ending ? std::string_view("running") : acceptance_state(a.status)},
      {"verdict", ending ? json::value(nullptr) : acceptance_verdict(a)},
      {"message", text_or_null(a.message)},
      {"submitted_at", text_or_null(a.submitted_at)},
      {"started_at", text_or_null(a.started_at)},
      {"finished_at", ending ? json::value(nullptr) : text_or_null(a.finished_at)},
      {"counts",
       {{"pass", a.n_pass}, {"marginal", a.n_marginal}, {"fail", a.n_fail}, {"error", a.n_error}}}};
}

json::object acceptance_state_event(std::int64_t id, std::string_view state,
                                    const json::value& verdict) {
  return {{"type", "acceptance"}, {"id", id}, {"state", state}, {"verdict", verdict}};
}

}  // namespace jointrig::acceptance
