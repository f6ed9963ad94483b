#include "server/storage/calibration_store.hpp"

#include "server/storage/sqlite.hpp"

namespace basintwin::server {

namespace {

using sqlite::Statement;

// spec_json is read with details only (it holds inline records: it may be megabytes).
constexpr const char* kColumns =
    "id, name, label, '' AS spec_json, base_floater, calibrated_floater, state, error, attempts, "
    "progress_json, created_at, started_at, finished_at";
constexpr const char* kColumnsWithSpec =
    "id, name, label, spec_json, base_floater, calibrated_floater, state, error, attempts, "
    "progress_json, created_at, started_at, finished_at";
constexpr const char* kDetailColumns = ", result_json, history_json, floater_json, curves_json";

CalibrationRecord read_row(const Statement& row, bool details) {
  CalibrationRecord c;
  c.id = row.column_int(0);
  c.name = row.column_text(1);
  c.label = row.column_text(2);
  c.spec_json = row.column_text(3);
  c.base_floater = row.column_text(4);
  c.calibrated_floater = row.column_text(5);
  c.state = parse_run_state(row.column_text(6)).value_or(RunState::kFailed);
  c.error = row.column_text(7);
  c.attempts = static_cast<int>(row.column_int(8));
  c.progress_json = row.column_text(9);
  c.created_at = row.column_int(10);
  c.started_at = row.column_optional_int(11);
  c.finished_at = row.column_optional_int(12);
  if (details) {
    c.result_json = row.column_optional_text(13);
    c.history_json = row.column_optional_text(14);
    c.floater_json = row.column_optional_text(15);
    c.curves_json = row.column_optional_text(16);
  }
  return c;
}

}  // namespace

std::int64_t CalibrationStore::insert(const NewCalibration& c) {
  std::int64_t id = 0;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement insert(db,
                     "INSERT INTO calibrations (name, label, spec_json, base_floater, "
                     "calibrated_floater, state, created_at) VALUES (?, ?, ?, ?, ?, 'QUEUED', ?)");
    insert.bind(1, c.name)
        .bind(2, c.label)
        .bind(3, c.spec_json)
        .bind(4, c.base_floater)
        .bind(5, c.calibrated_floater)
        .bind(6, now_ms())
        .run();
    id = db.last_insert_rowid();
  });
  return id;
}

std::optional<CalibrationRecord> CalibrationStore::get(std::int64_t id, bool details) {
  std::optional<CalibrationRecord> out;
  store_.read_snapshot([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + (details ? kColumnsWithSpec : kColumns) +
                             (details ? kDetailColumns : "") + " FROM calibrations WHERE id = ?");
    select.bind(1, id);
    if (select.step()) out = read_row(select, details);
  });
  return out;
}

std::vector<CalibrationRecord> CalibrationStore::list(std::optional<RunState> state,
                                                      std::int64_t after_id, int limit) {
  std::vector<CalibrationRecord> out;
  store_.read_snapshot([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kColumns +
                             " FROM calibrations WHERE id > ? AND (? IS NULL OR state = ?) "
                             "ORDER BY id LIMIT ?");
    select.bind(1, after_id);
    if (state) {
      select.bind(2, to_string(*state)).bind(3, to_string(*state));
    } else {
      select.bind_null(2).bind_null(3);
    }
    select.bind(4, limit);
    while (select.step()) out.push_back(read_row(select, false));
  });
  return out;
}

std::vector<std::int64_t> CalibrationStore::queued_ids() {
  std::vector<std::int64_t> ids;
  store_.read_snapshot([&](sqlite::Connection& db) {
    Statement select(db, "SELECT id FROM calibrations WHERE state = 'QUEUED' ORDER BY id");
    while (select.step()) ids.push_back(select.column_int(0));
  });
  return ids;
}

std::optional<std::int64_t> CalibrationStore::find_by_floater(const std::string& floater) {
  std::optional<std::int64_t> id;
  store_.read_snapshot([&](sqlite::Connection& db) {
    Statement select(db,
                     "SELECT id FROM calibrations WHERE calibrated_floater = ? AND state IN "
                     "('QUEUED', 'RUNNING', 'SUCCEEDED') ORDER BY id LIMIT 1");
    select.bind(1, floater);
    if (select.step()) id = select.column_int(0);
  });
  return id;
}

bool CalibrationStore::mark_running(std::int64_t id) {
  bool changed = false;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement update(db,
                     "UPDATE calibrations SET state = 'RUNNING', attempts = attempts + 1, "
                     "started_at = ?, progress_json = '{}' WHERE id = ? AND state = 'QUEUED'");
    update.bind(1, now_ms()).bind(2, id).run();
    changed = db.changes() > 0;
  });
  return changed;
}

bool CalibrationStore::update_progress(std::int64_t id, const std::string& progress_json) {
  bool changed = false;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement update(db,
                     "UPDATE calibrations SET progress_json = ? WHERE id = ? AND state = "
                     "'RUNNING'");
    update.bind(1, progress_json).bind(2, id).run();
    changed = db.changes() > 0;
  });
  return changed;
}

bool CalibrationStore::finish(std::int64_t id, const CalibrationOutcomeRecord& o) {
  bool changed = false;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement update(db,
                     "UPDATE calibrations SET state = ?, error = ?, progress_json = ?, "
                     "result_json = ?, history_json = ?, floater_json = ?, curves_json = ?, "
                     "finished_at = ? WHERE id = ? AND state = 'RUNNING'");
    update.bind(1, to_string(o.state))
        .bind(2, o.error)
        .bind(3, o.progress_json)
        .bind(4, o.result_json)
        .bind(5, o.history_json)
        .bind(6, o.floater_json)
        .bind(7, o.curves_json)
        .bind(8, now_ms())
        .bind(9, id)
        .run();
    changed = db.changes() > 0;
  });
  return changed;
}

bool CalibrationStore::cancel_queued(std::int64_t id) {
  bool changed = false;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement update(db,
                     "UPDATE calibrations SET state = 'CANCELLED', error = 'cancelled before it "
                     "started', finished_at = ? WHERE id = ? AND state = 'QUEUED'");
    update.bind(1, now_ms()).bind(2, id).run();
    changed = db.changes() > 0;
  });
  return changed;
}

bool CalibrationStore::requeue(std::int64_t id) {
  bool changed = false;
  store_.write_transaction([&](sqlite::Connection& db) {
    Statement update(db,
                     "UPDATE calibrations SET state = 'QUEUED', started_at = NULL, "
                     "progress_json = '{}', attempts = MAX(attempts - 1, 0) WHERE id = ? AND "
                     "state = 'RUNNING'");
    update.bind(1, id).run();
    changed = db.changes() > 0;
  });
  return changed;
}

std::vector<std::int64_t> CalibrationStore::requeue_interrupted(int max_attempts) {
  std::vector<std::int64_t> ids;
  store_.write_transaction([&](sqlite::Connection& db) {
    {
      Statement fail(db,
                     "UPDATE calibrations SET state = 'FAILED', finished_at = ?, error = "
                     "'interrupted: the server stopped during the fit ' || attempts || ' "
                     "time(s) (it is started again from the beginning after a restart, at most ' "
                     "|| ? || ' times)' WHERE state = 'RUNNING' AND attempts >= ?");
      fail.bind(1, now_ms()).bind(2, max_attempts).bind(3, max_attempts).run();
    }
    {
      Statement select(db, "SELECT id FROM calibrations WHERE state = 'RUNNING' ORDER BY id");
      while (select.step()) ids.push_back(select.column_int(0));
    }
    db.exec(
        "UPDATE calibrations SET state = 'QUEUED', started_at = NULL, progress_json = '{}' "
        "WHERE state = 'RUNNING'");
  });
  return ids;
}

}  // namespace basintwin::server
