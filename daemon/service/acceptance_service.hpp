#pragma once
// The REST side of joints and their acceptance (issue 14; web/API.md "Joints", "Recipes",
// "Acceptance"): the request bodies checked field by field (a 400 names the field, an unknown
// field too), the store's rows as the API's JSON (daemon/acceptance/acceptance_records.hpp), the
// recipes of the recipes folder, and the submission of an acceptance into the queue as an
// experiment of type "acceptance" (daemon/acceptance/acceptance_runner.hpp runs it).
//
// Errors: an unknown serial or acceptance 404; a duplicate serial 409 ("serial"); deleting a
// joint that has acceptance runs 409; an acceptance of a joint without calibration 409
// ("calibration"), with a calibration past its due date (due_on before today, UTC) 409
// ("calibration.due_on"), of a recipe for another variant 409 ("recipe"), of a joint whose
// profile is not the rig's 409 ("profile"); a full queue 409 queue_full.

#include <boost/json.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "daemon/acceptance/recipe.hpp"
#include "daemon/scheduler/scheduler.hpp"
#include "db/store.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig {

class AcceptanceService {
 public:
  /// `recipes_dir`: the folder of recipe files (*.toml); `profile`: the rig's.
  AcceptanceService(db::Store& store, Scheduler& scheduler, const RigProfile& profile,
                    std::filesystem::path recipes_dir);

  boost::json::value joints();
  boost::json::value create_joint(const boost::json::object& body, const std::string& who);
  boost::json::value joint(const std::string& serial);
  boost::json::value update_joint(const std::string& serial, const boost::json::object& body,
                                  const std::string& who);
  boost::json::value delete_joint(const std::string& serial, const std::string& who);
  boost::json::value calibrations(const std::string& serial);
  boost::json::value add_calibration(const std::string& serial, const boost::json::object& body,
                                     const std::string& who);
  boost::json::value history(const std::string& serial, const std::vector<std::string>& golden);
  boost::json::value recipes();
  /// Queues the acceptance; its summary (state "queued").
  boost::json::object submit(const boost::json::object& body, const std::string& who);
  boost::json::value acceptances(const std::string& serial);
  boost::json::value acceptance(std::int64_t id);
  std::string report(std::int64_t id);
  std::string certificate(std::int64_t id);

  [[nodiscard]] const std::filesystem::path& recipes_dir() const { return recipes_dir_; }

 private:
  struct RecipeFile {
    std::filesystem::path file;
    std::string text;
    acceptance::Recipe recipe;
  };
  /// The recipe named `name` in the folder; 400 naming "recipe" when there is none.
  RecipeFile find_recipe(const std::string& name) const;
  /// The acceptance's summary; `running` is the scheduler's current experiment, read before the
  /// store so that a battery ending meanwhile is seen with its whole report (an abort writes the
  /// experiment `cancelled` before the battery has written its verdict).
  static boost::json::object summary(const db::AcceptanceRecord& a,
                                     std::optional<std::int64_t> running);
  boost::json::object joint_document(const db::JointRecord& j);
  std::vector<boost::json::object> records(std::int64_t id, const std::string& kind = {});

  db::Store& store_;
  Scheduler& scheduler_;
  const RigProfile& profile_;
  std::filesystem::path recipes_dir_;
};

/// Today's date, UTC, "YYYY-MM-DD".
std::string utc_today();

}  // namespace jointrig
