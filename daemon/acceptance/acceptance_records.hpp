#pragma once
// The daemon's view of joints and their acceptances (issue 14) as JSON, shared by the queue's
// runner (acceptance_runner.hpp: the report header's joint record, the stream's events) and the
// REST API (web/API.md "Joints" and "Acceptance"). The store's rows are db/records.hpp's.
//
// An acceptance's state follows its experiment's status: queued, running; completed, failed and
// tripped are "finished" (the verdict says how), cancelled (an abort: the battery ends ERROR with
// its finished measurements), interrupted (the daemon stopped or died: the partial report stays,
// no verdict). The verdict is the report's verdict record in capitals (PASS, MARGINAL, FAIL,
// ERROR); a finished acceptance without one (it could not start: a tripped rig, an unreadable
// recipe) is ERROR; otherwise null until the battery has ended.

#include <boost/json/object.hpp>
#include <boost/json/value.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "db/records.hpp"

namespace jointrig::acceptance {

/// The experiment type of an acceptance in the queue.
inline constexpr std::string_view kAcceptanceType = "acceptance";

/// {version, sensor_serial, calibrated_on, due_on, scale, offset_Nm, created_at}.
boost::json::object calibration_json(const db::CalibrationRecord& c);
/// {serial, variant, profile, firmware_version, created_at, calibration: {...} | null}.
boost::json::object joint_json(const db::JointRecord& j,
                               const std::optional<db::CalibrationRecord>& calibration);
/// queued, running, finished, cancelled or interrupted.
std::string_view acceptance_state(db::ExperimentStatus status);
/// PASS, MARGINAL, FAIL, ERROR or null (see above).
boost::json::value acceptance_verdict(const db::AcceptanceRecord& a);
/// web/API.md's AcceptanceSummary: {id, experiment_id, serial, recipe: {name, version, hash},
/// calibration_version, state, verdict, submitted_at, started_at, finished_at, counts: {pass,
/// marginal, fail, error}}.
///
/// `still_running`: the scheduler still runs the battery although its experiment is final (an
/// abort writes `cancelled` at once; the battery writes its last records and its verdict after).
/// Such an acceptance reads `running`, with no verdict and no finished_at, until the battery has
/// returned: a final state always comes with the whole report.
boost::json::object acceptance_summary(const db::AcceptanceRecord& a, bool still_running = false);
/// The stream's state event {"type": "acceptance", "id", "state", "verdict"}.
boost::json::object acceptance_state_event(std::int64_t id, std::string_view state,
                                           const boost::json::value& verdict);

}  // namespace jointrig::acceptance
