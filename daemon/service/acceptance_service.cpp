#include "daemon/service/acceptance_service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "daemon/acceptance/acceptance_records.hpp"
#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/acceptance/certificate.hpp"
#include "db/errors.hpp"
#include "rt_core/core/field_error.hpp"
#include "web/api_error.hpp"
#include "web/json_text.hpp"

namespace jointrig {

namespace json = boost::json;
using web::ApiError;

namespace {

constexpr std::size_t kMaxText = 200;

// Runs `f`, translating the store's and scheduler's errors into API errors; a message that
// begins with "<field>: " names that field.
template <class F>
auto api(F&& f) -> decltype(f()) {
  const auto field_of = [](const std::string& what) {
    const auto colon = what.find(": ");
    const std::string head = colon == std::string::npos ? "" : what.substr(0, colon);
    return head.find(' ') == std::string::npos ? head : std::string();
  };
  try {
    return f();
  } catch (const QueueFull& e) {
    throw ApiError(409, "queue_full", e.what());
  } catch (const db::NotFound& e) {
    throw ApiError(404, "not_found", e.what(), field_of(e.what()));
  } catch (const db::Conflict& e) {
    throw ApiError(409, "conflict", e.what(), field_of(e.what()));
  }
}

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw ApiError::bad_request(field + ": " + why, field);
}

void check_serial(const std::string& serial, const std::string& field) {
  if (serial.empty()) bad(field, "must be a non-empty string");
  if (serial.size() > 64) bad(field, "at most 64 characters");
  for (const char c : serial) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '-' && c != '_' && c != '.') {
      bad(field, "'" + serial + "': only letters, digits, '-', '_' and '.'");
    }
  }
}

void only_fields(const json::object& body, std::initializer_list<const char*> allowed) {
  for (const auto& member : body) {
    const std::string_view k = member.key();
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      bad(std::string(k), "unknown field (allowed: " + list + ")");
    }
  }
}

// A string field: nullopt when absent and not required.
std::optional<std::string> text_field(const json::object& body, const char* field, bool required,
                                      bool non_empty) {
  const auto* v = body.if_contains(field);
  if (v == nullptr) {
    if (required) bad(field, "is required");
    return std::nullopt;
  }
  if (!v->is_string()) bad(field, "must be a string");
  std::string s(v->as_string());
  if (non_empty && s.empty()) bad(field, "must not be empty");
  if (s.size() > kMaxText) bad(field, "at most " + std::to_string(kMaxText) + " characters");
  for (const char c : s) {
    if (static_cast<unsigned char>(c) < 0x20) bad(field, "must not hold control characters");
  }
  return s;
}

double number_field(const json::object& body, const char* field) {
  const auto* v = body.if_contains(field);
  if (v == nullptr) bad(field, "is required");
  if (!v->is_number()) bad(field, "must be a number");
  const double x = v->to_number<double>();
  if (!std::isfinite(x)) bad(field, "must be finite");
  return x;
}

// "YYYY-MM-DD", a real calendar date.
std::string date_field(const json::object& body, const char* field) {
  std::string s = *text_field(body, field, true, true);
  const auto digits = [&](std::size_t from, std::size_t n) {
    for (std::size_t i = from; i < from + n; ++i) {
      if (std::isdigit(static_cast<unsigned char>(s[i])) == 0) return false;
    }
    return true;
  };
  if (s.size() != 10 || s[4] != '-' || s[7] != '-' || !digits(0, 4) || !digits(5, 2) ||
      !digits(8, 2)) {
    bad(field, "'" + s + "' is not a date YYYY-MM-DD");
  }
  const std::chrono::year_month_day d{std::chrono::year(std::stoi(s.substr(0, 4))),
                                      std::chrono::month(std::stoul(s.substr(5, 2))),
                                      std::chrono::day(std::stoul(s.substr(8, 2)))};
  if (!d.ok()) bad(field, "'" + s + "' is not a calendar date");
  return s;
}

json::value upper_or_null(const json::value& v) {
  if (!v.is_string()) return nullptr;
  std::string s(v.as_string());
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return json::value(s);
}

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) throw std::runtime_error(file.string() + ": cannot read");
  return text.str();
}

std::vector<std::filesystem::path> recipe_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::string utc_today() {
  const auto today = std::chrono::floor<std::chrono::days>(std::chrono::system_clock::now());
  const std::chrono::year_month_day d{today};
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02u", static_cast<int>(d.year()),
                static_cast<unsigned>(d.month()), static_cast<unsigned>(d.day()));
  return buf;
}

AcceptanceService::AcceptanceService(db::Store& store, Scheduler& scheduler,
                                     const RigProfile& profile, std::filesystem::path recipes_dir)
    : store_(store),
      scheduler_(scheduler),
      profile_(profile),
      recipes_dir_(std::move(recipes_dir)) {}

json::object AcceptanceService::summary(const db::AcceptanceRecord& a,
                                        std::optional<std::int64_t> running) {
  return acceptance::acceptance_summary(a, running == a.experiment_id);
}

json::object AcceptanceService::joint_document(const db::JointRecord& j) {
  const auto running = scheduler_.current();  // before the store: see summary()
  json::object o = acceptance::joint_json(j, store_.latest_calibration(j.serial));
  const auto last = store_.acceptances(j.serial, 1);
  if (last.empty()) {
    o["last_acceptance"] = nullptr;
  } else {
    const json::object s = summary(last.front(), running);
    o["last_acceptance"] = {{"id", s.at("id")},
                            {"state", s.at("state")},
                            {"verdict", s.at("verdict")},
                            {"finished_at", s.at("finished_at")}};
  }
  return o;
}

json::value AcceptanceService::joints() {
  json::array out;
  for (const auto& j : store_.joints()) out.push_back(joint_document(j));
  return {{"joints", std::move(out)}};
}

json::value AcceptanceService::create_joint(const json::object& body, const std::string& who) {
  return api([&] {
    only_fields(body, {"serial", "variant", "profile", "firmware_version"});
    const std::string serial = *text_field(body, "serial", true, true);
    check_serial(serial, "serial");
    db::JointFields f;
    f.variant = *text_field(body, "variant", true, true);
    f.profile = text_field(body, "profile", false, true).value_or(profile_.name);
    f.firmware_version = text_field(body, "firmware_version", false, false).value_or("");
    store_.add_joint(serial, f, who);
    return json::value(joint_document(store_.joint(serial)));
  });
}

json::value AcceptanceService::joint(const std::string& serial) {
  return api([&] { return json::value(joint_document(store_.joint(serial))); });
}

json::value AcceptanceService::update_joint(const std::string& serial, const json::object& body,
                                            const std::string& who) {
  return api([&] {
    only_fields(body, {"serial", "variant", "profile", "firmware_version"});
    db::JointRecord j = store_.joint(serial);
    if (const auto s = text_field(body, "serial", false, true); s && *s != serial) {
      bad("serial", "a joint's serial cannot be changed (it is the key of its evidence)");
    }
    if (body.empty()) bad("body", "give at least one of variant, profile, firmware_version");
    if (const auto v = text_field(body, "variant", false, true)) j.fields.variant = *v;
    if (const auto v = text_field(body, "profile", false, true)) j.fields.profile = *v;
    if (const auto v = text_field(body, "firmware_version", false, false)) {
      j.fields.firmware_version = *v;
    }
    store_.update_joint(serial, j.fields, who);
    return json::value(joint_document(store_.joint(serial)));
  });
}

json::value AcceptanceService::delete_joint(const std::string& serial, const std::string& who) {
  return api([&] {
    store_.delete_joint(serial, who);
    return json::value{{"serial", serial}, {"deleted", true}};
  });
}

json::value AcceptanceService::calibrations(const std::string& serial) {
  return api([&] {
    (void)store_.joint(serial);
    json::array out;
    for (const auto& c : store_.calibrations(serial))
      out.push_back(acceptance::calibration_json(c));
    return json::value{{"calibrations", std::move(out)}};
  });
}

json::value AcceptanceService::add_calibration(const std::string& serial, const json::object& body,
                                               const std::string& who) {
  return api([&] {
    (void)store_.joint(serial);  // 404 before the body's checks
    only_fields(body, {"sensor_serial", "calibrated_on", "due_on", "scale", "offset_Nm"});
    db::CalibrationFields f;
    f.sensor_serial = *text_field(body, "sensor_serial", true, true);
    f.calibrated_on = date_field(body, "calibrated_on");
    f.due_on = date_field(body, "due_on");
    if (f.due_on < f.calibrated_on) {
      bad("due_on", f.due_on + " is before calibrated_on " + f.calibrated_on);
    }
    f.scale = number_field(body, "scale");
    if (!(f.scale > 0.0)) bad("scale", "must be > 0 (the sensor's gain)");
    f.offset_Nm = number_field(body, "offset_Nm");
    return json::value(acceptance::calibration_json(store_.add_calibration(serial, f, who)));
  });
}

AcceptanceService::RecipeFile AcceptanceService::find_recipe(const std::string& name) const {
  for (const auto& file : recipe_files(recipes_dir_)) {
    try {
      std::string text = read_bytes(file);
      acceptance::Recipe r = acceptance::parse_recipe(text, file.string(), file.stem().string(),
                                                      acceptance::find_test);
      if (r.name == name) return {file, std::move(text), std::move(r)};
    } catch (const std::exception&) {  // listed with its error by recipes()
    }
  }
  bad("recipe", "no recipe named '" + name + "' in " + recipes_dir_.string() +
                    " (GET /api/v1/recipes lists them)");
}

json::value AcceptanceService::recipes() {
  json::array out;
  json::array errors;
  for (const auto& file : recipe_files(recipes_dir_)) {
    try {
      const acceptance::Recipe r = acceptance::parse_recipe(
          read_bytes(file), file.string(), file.stem().string(), acceptance::find_test);
      json::array tests;
      for (const auto& t : r.tests) tests.emplace_back(t.name);
      out.push_back(json::object{{"name", r.name},
                                 {"version", r.version},
                                 {"hash", r.sha256},
                                 {"controller", r.controller},
                                 {"variant", r.variant},
                                 {"file", file.filename().string()},
                                 {"tests", std::move(tests)}});
    } catch (const std::exception& e) {
      errors.push_back(json::object{{"file", file.filename().string()}, {"message", e.what()}});
    }
  }
  return {{"recipes", std::move(out)}, {"errors", std::move(errors)}};
}

json::object AcceptanceService::submit(const json::object& body, const std::string& who) {
  return api([&] {
    only_fields(body, {"serial", "recipe"});
    const std::string serial = *text_field(body, "serial", true, true);
    const std::string name = *text_field(body, "recipe", true, true);
    const db::JointRecord j = store_.joint(serial);
    const RecipeFile recipe = find_recipe(name);
    if (recipe.recipe.variant != j.fields.variant) {
      throw ApiError(409, "conflict",
                     "recipe: recipe '" + name + "' is for variant '" + recipe.recipe.variant +
                         "', joint " + serial + " is of variant '" + j.fields.variant + "'",
                     "recipe");
    }
    if (j.fields.profile != profile_.name) {
      throw ApiError(409, "conflict",
                     "profile: joint " + serial + " has the nominal profile '" + j.fields.profile +
                         "', the rig runs profile '" + profile_.name + "'",
                     "profile");
    }
    const auto cal = store_.latest_calibration(serial);
    if (!cal) {
      throw ApiError(409, "conflict",
                     "calibration: joint " + serial +
                         " has no torque sensor calibration: POST /api/v1/joints/" + serial +
                         "/calibrations first",
                     "calibration");
    }
    const std::string today = utc_today();
    if (cal->fields.due_on < today) {
      throw ApiError(409, "conflict",
                     "calibration.due_on: the torque sensor's calibration " +
                         std::to_string(cal->version) + " of joint " + serial + " was due on " +
                         cal->fields.due_on + " (today is " + today +
                         "): calibrate it and add the new calibration",
                     "calibration.due_on");
    }
    db::NewAcceptance a;
    a.serial = serial;
    a.calibration_version = cal->version;
    a.recipe_name = recipe.recipe.name;
    a.recipe_version = recipe.recipe.version;
    a.recipe_hash = recipe.recipe.sha256;
    a.recipe_text = recipe.text;
    const std::string plan = json_text(json::object{{"serial", serial},
                                                    {"recipe", recipe.recipe.name},
                                                    {"recipe_sha256", recipe.recipe.sha256},
                                                    {"calibration_version", cal->version}});
    // Read under the scheduler's lock, before the worker can start it: the answer is the
    // acceptance as queued.
    std::optional<db::AcceptanceRecord> queued;
    (void)scheduler_.submit_with([&] {
      const std::int64_t id =
          store_.add_acceptance({std::string(acceptance::kAcceptanceType), plan, who, {}}, a);
      queued = store_.acceptance(id);
      return queued->experiment_id;
    });
    return acceptance::acceptance_summary(*queued);
  });
}

json::value AcceptanceService::acceptances(const std::string& serial) {
  return api([&] {
    if (!serial.empty()) (void)store_.joint(serial);
    const auto running = scheduler_.current();
    json::array out;
    for (const auto& a : store_.acceptances(serial)) out.push_back(summary(a, running));
    return json::value{{"acceptances", std::move(out)}};
  });
}

std::vector<json::object> AcceptanceService::records(std::int64_t id, const std::string& kind) {
  std::vector<json::object> out;
  for (const auto& text : store_.acceptance_records(id, kind)) {
    out.push_back(json::parse(text).as_object());
  }
  return out;
}

json::value AcceptanceService::acceptance(std::int64_t id) {
  return api([&] {
    const auto running = scheduler_.current();
    json::object o = summary(store_.acceptance(id), running);
    json::array rs;
    for (auto& r : records(id)) rs.emplace_back(std::move(r));
    o["records"] = std::move(rs);
    return json::value(std::move(o));
  });
}

std::string AcceptanceService::report(std::int64_t id) {
  return api([&] {
    (void)store_.acceptance(id);
    std::string out;
    for (const auto& text : store_.acceptance_records(id)) out += text + "\n";
    return out;
  });
}

std::string AcceptanceService::certificate(std::int64_t id) {
  return api([&] {
    const db::AcceptanceRecord a = store_.acceptance(id);
    const auto rs = records(id);
    if (rs.empty()) {
      throw ApiError::conflict("acceptance " + std::to_string(id) + " is " +
                               std::string(acceptance::acceptance_state(a.status)) +
                               " and has no report yet: no certificate");
    }
    return acceptance::certificate_html(rs);
  });
}

json::value AcceptanceService::history(const std::string& serial,
                                       const std::vector<std::string>& golden) {
  return api([&] {
    (void)store_.joint(serial);
    // The measurements of one acceptance: {name, test, unit, value, verdict}.
    const auto measurements = [&](std::int64_t id) {
      json::array out;
      for (const auto& r : records(id, "measurement")) {
        out.push_back(json::object{{"name", r.at("name")},
                                   {"test", r.at("test")},
                                   {"unit", r.at("unit")},
                                   {"value", r.at("value")},
                                   {"verdict", upper_or_null(r.at("verdict"))}});
      }
      return out;
    };
    json::value golden_doc = nullptr;
    std::map<std::string, std::pair<double, double>> spread;  // name -> (mean, sd)
    if (!golden.empty()) {
      std::map<std::string, std::vector<double>> values;
      json::array serials;
      json::array ids;
      for (const auto& g : golden) {
        if (!store_.find_joint(g)) {
          throw ApiError(404, "not_found", "golden: no joint with serial '" + g + "'", "golden");
        }
        std::optional<db::AcceptanceRecord> done;
        for (const auto& a : store_.acceptances(g)) {
          if (acceptance::acceptance_state(a.status) == "finished" &&
              (a.verdict == "pass" || a.verdict == "marginal" || a.verdict == "fail")) {
            done = a;
            break;
          }
        }
        if (!done) {
          throw ApiError(409, "conflict",
                         "golden: joint " + g + " has no finished acceptance with a verdict",
                         "golden");
        }
        serials.emplace_back(g);
        ids.emplace_back(done->id);
        for (const auto& m : measurements(done->id)) {
          const json::object& o = m.as_object();
          if (o.at("value").is_number()) {
            values[std::string(o.at("name").as_string())].push_back(
                o.at("value").to_number<double>());
          }
        }
      }
      json::object stats;
      for (const auto& [name, v] : values) {
        double mean = 0.0;
        for (const double x : v) mean += x;
        mean /= static_cast<double>(v.size());
        double ss = 0.0;
        for (const double x : v) ss += (x - mean) * (x - mean);
        const double sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
        spread[name] = {mean, sd};
        stats[name] = {{"n", v.size()},
                       {"mean", mean},
                       {"sd", sd},
                       {"min", *std::min_element(v.begin(), v.end())},
                       {"max", *std::max_element(v.begin(), v.end())}};
      }
      golden_doc = json::object{{"serials", std::move(serials)},
                                {"acceptances", std::move(ids)},
                                {"measurements", stats}};
    }
    const auto running = scheduler_.current();
    json::array out;
    for (const auto& a : store_.acceptances(serial)) {
      json::object s = summary(a, running);
      json::array ms = measurements(a.id);
      if (!golden.empty()) {
        for (auto& m : ms) {
          json::object& o = m.as_object();
          const auto it = spread.find(std::string(o.at("name").as_string()));
          json::value z = nullptr;
          if (it != spread.end() && it->second.second > 0.0 && o.at("value").is_number()) {
            z = (o.at("value").to_number<double>() - it->second.first) / it->second.second;
          }
          o["golden_z"] = z;
        }
      }
      s["measurements"] = std::move(ms);
      out.emplace_back(std::move(s));
    }
    return json::value{{"serial", serial}, {"acceptances", std::move(out)}, {"golden", golden_doc}};
  });
}

}  // namespace jointrig
