#pragma once
// The daemon's implementation of web::LabApi: the REST API's view of the scheduler, the store,
// the runner (rig, supervisor) and the analysis. Translates the daemon's errors into API errors:
// a bad plan is 400 naming its field, db::NotFound 404, db::Conflict 409 (QueueFull: 409
// queue_full).

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "daemon/engine/daemon_runner.hpp"
#include "daemon/plan/plan.hpp"
#include "daemon/scheduler/scheduler.hpp"
#include "daemon/service/acceptance_service.hpp"
#include "db/store.hpp"
#include "web/lab_api.hpp"
#include "web/server.hpp"

namespace jointrig {

class LabService : public web::LabApi {
 public:
  LabService(db::Store& store, Scheduler& scheduler, DaemonRunner& runner,
             const web::Authenticator& auth, std::string version,
             std::function<void(const std::string&)> publish);

  boost::json::value health() override;
  boost::json::value rig() override;
  boost::json::value submit(const boost::json::value& plan, const std::string& who) override;
  boost::json::value list(const web::ListQuery& query) override;
  /// Cached per query until the store's revision changes: a dashboard or script polling the
  /// list costs a string copy, not a hundred documents.
  std::string list_body(const web::ListQuery& query) override;
  boost::json::value get(std::int64_t id) override;
  boost::json::value cancel(std::int64_t id, const std::string& who) override;
  boost::json::value abort(std::int64_t id, const std::string& who) override;
  boost::json::value rerun(std::int64_t id, const std::string& who) override;
  boost::json::value queue() override;
  boost::json::value pause(const std::string& who) override;
  boost::json::value resume(const std::string& who) override;
  boost::json::value move(std::int64_t id, std::size_t position, const std::string& who) override;
  web::SampleSet samples(std::int64_t id, const web::SampleQuery& query) override;
  /// Written to a temporary file chunk by chunk from the store, through the reader of the JSON
  /// and CSV downloads (daemon/results/hdf5_export.hpp), then streamed from the file, whose name
  /// is removed at once (the open file goes when the download ends or breaks).
  std::shared_ptr<web::BodyStream> samples_hdf5(std::int64_t id,
                                                const web::SampleQuery& query) override;
  /// A window at a time from the store's read connections (a streamed download).
  std::unique_ptr<web::SampleSource> open_samples(std::int64_t id,
                                                  const web::SampleQuery& query) override;
  boost::json::value metrics(std::int64_t id) override;
  boost::json::value frf(std::int64_t id) override;
  boost::json::value analysis(const std::string& kind, const boost::json::object& params) override;
  boost::json::value plan_schema() override;
  /// Latches the e-stop (DaemonRunner::estop), then after_estop(), and answers health().
  boost::json::value estop(const std::string& who) override;
  /// What follows a latched e-stop: the queue paused in memory and the clients told; nothing
  /// here waits for the store (Scheduler::pause_now: its worker stores the pause right after, and
  /// a store that refuses it is logged and changes nothing). For the local control socket, which
  /// answers once the latch is confirmed and then calls this.
  void after_estop(const std::string& who);
  boost::json::value reset(const std::string& who) override;
  /// DaemonRunner::rig_check(); 409 while an experiment runs or the queue is about to start one.
  boost::json::value rig_check(const boost::json::object& params, const std::string& who) override;
  boost::json::value tokens() override;
  boost::json::value create_token(const std::string& name, const std::string& role) override;
  boost::json::value revoke_token(const std::string& name) override;

  // Joints and acceptance: forwarded to the AcceptanceService once wired (404 before).
  boost::json::value joints() override;
  boost::json::value create_joint(const boost::json::object& body, const std::string& who) override;
  boost::json::value joint(const std::string& serial) override;
  boost::json::value update_joint(const std::string& serial, const boost::json::object& body,
                                  const std::string& who) override;
  boost::json::value delete_joint(const std::string& serial, const std::string& who) override;
  boost::json::value calibrations(const std::string& serial) override;
  boost::json::value add_calibration(const std::string& serial, const boost::json::object& body,
                                     const std::string& who) override;
  boost::json::value joint_history(const std::string& serial,
                                   const std::vector<std::string>& golden) override;
  boost::json::value recipes() override;
  /// Queues it; the stream is told (a queue event and the acceptance's state "queued").
  boost::json::value submit_acceptance(const boost::json::object& body,
                                       const std::string& who) override;
  boost::json::value acceptances(const std::string& serial) override;
  boost::json::value acceptance(std::int64_t id) override;
  std::string acceptance_report(std::int64_t id) override;
  std::string acceptance_certificate(std::int64_t id) override;
  void set_acceptance(AcceptanceService* acceptance) { acceptance_ = acceptance; }

  /// Token management, provided by the token store once wired (null: not available).
  struct TokenOps {
    std::function<boost::json::value()> list;
    std::function<boost::json::value(const std::string&, const std::string&)> create;
    std::function<boost::json::value(const std::string&)> revoke;
  };
  void set_token_ops(TokenOps ops) { token_ops_ = std::move(ops); }

 private:
  /// {paused, running, length, max_queued}: the queue without its order (O(1)).
  boost::json::object queue_summary();
  boost::json::object experiment_json(const db::ExperimentRecord& e);
  boost::json::object build_experiment_json(const db::ExperimentRecord& e);
  std::optional<db::RunRecord> last_run(std::int64_t id);
  /// The run's own sample period (the profile's only for a run that never stored one).
  [[nodiscard]] double period_of(const db::RunRecord& run) const;
  RigProfile profile_of(const boost::json::object& params) const;
  /// The pre-run stability check (daemon/plan/stability_check.hpp): throws 409 "unstable" with the
  /// margins for an unstable loop, unless the plan overrides it (the route has checked that the
  /// caller is an admin), which is logged.
  void check_stability_of(const ExperimentPlan& plan, const std::string& who) const;
  void event(const std::string& name, std::optional<std::int64_t> id);

  db::Store& store_;
  Scheduler& scheduler_;
  DaemonRunner& runner_;
  const web::Authenticator& auth_;
  std::string version_;
  std::function<void(const std::string&)> publish_;
  TokenOps token_ops_;
  AcceptanceService* acceptance_ = nullptr;
  /// acceptance_, or 404.
  AcceptanceService& acceptance_service() const;

  static constexpr std::size_t kMaxCachedLists = 16;
  static constexpr std::size_t kMaxCachedDocuments = 4096;
  struct CachedList {
    std::string key;  // the query
    std::int64_t revision = -1;
    std::string body;
  };
  std::mutex cache_mutex_;  // guards the two caches
  std::vector<CachedList> lists_;
  // An experiment in a final state never changes again: its document is built once.
  std::unordered_map<std::int64_t, boost::json::object> final_documents_;
};

}  // namespace jointrig
