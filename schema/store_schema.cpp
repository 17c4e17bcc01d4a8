// The schema: a new store's tables and the migrations of an older store
// (schema_v1.sql .. schema_v9.sql). The only includer of the generated schema_sql.hpp.
#include "store_internal.hpp"

#include "evaluation/digest.hpp"
#include "schema_sql.hpp"

namespace cafarm::store {

using detail::Stmt;
using detail::result_columns;
using detail::result_from_row;

void Store::init_schema() {
  // Under the write lock: another process creating the same new file at the
  // same moment has either made the schema already (then this one only
  // checks it) or waits for this transaction (issue 12: two `cafarm run` on
  // one new store).
  bool made_by_another = false;
  in_transaction([&] {
    Stmt tables(db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'campaigns'");
    tables.step();
    made_by_another = tables.i64(0) > 0;
    if (made_by_another) return;
    exec(detail::kSchemaV1Sql);
    exec(detail::kSchemaV2Sql);
    exec(detail::kSchemaV3Sql);
    exec(detail::kSchemaV4Sql);
    exec(detail::kSchemaV5Sql);
    rewrite_checks();
    exec(detail::kSchemaV7Sql);
    drop_result_text();
    exec(detail::kSchemaV9Sql);
  });
  if (made_by_another && check_header() < kSchemaVersion) migrate_older();
}

void Store::migrate_older() {
  std::int64_t version = 0;
  in_transaction([&] {
    // Another process may have upgraded it between the check and the lock.
    Stmt v(db_, "PRAGMA user_version");
    v.step();
    version = v.i64(0);
    if (version < 2) exec(detail::kSchemaV2Sql);
    if (version < 3) exec(detail::kSchemaV3Sql);
    if (version < 4) exec(detail::kSchemaV4Sql);
    if (version < 5) {
      exec(detail::kSchemaV5Sql);
      fill_resolved_parameters();
    }
    if (version < 6) rewrite_checks();
    if (version < 7) exec(detail::kSchemaV7Sql);
    if (version < 8) drop_result_text();
    if (version < 9) exec(detail::kSchemaV9Sql);
  });
  migrated_ = version < kSchemaVersion;
}

void Store::edit_table_text(const char* sql) {
  // SQLite's documented way to change what it cannot ALTER when every row
  // already satisfies the change (lang_altertable.html, "Making Other Kinds
  // Of Table Schema Changes"): `sql` edits sqlite_master under
  // writable_schema, then schema_version + 1 makes every connection read the
  // new text.
  Stmt before(db_, "PRAGMA schema_version");
  before.step();
  const std::int64_t schema_version = before.i64(0);
  exec(sql);
  exec(("PRAGMA schema_version = " + std::to_string(schema_version + 1)).c_str());
}

void Store::rewrite_checks() {
  edit_table_text(detail::kSchemaV6Sql);
  Stmt left(db_,
            "SELECT group_concat(name, ', ') FROM sqlite_master WHERE type = 'table' AND "
            "name IN ('jobs', 'results', 'workers') AND instr(sql, ' IN (''') > 0");
  left.step();
  if (!left.null(0))
    throw StoreError(path_ + ": schema upgrade to version 6: the CHECK constraints of " + left.text(0) +
                     " are not the ones this cafarm made (edited outside cafarm?); the store is unchanged");
}

void Store::drop_result_text() {
  // Only if nothing is lost: every success has an outcome and every failure
  // none (the new CHECK), and every stored text is the one its typed columns
  // give, so every digest stays what it was (schema_v8.sql).
  const std::string unchanged = "; the store is unchanged (this cafarm cannot upgrade it; the cafarm that made it still reads it)";
  Stmt split(db_,
             "SELECT count(*), min(campaign_id), min(job) FROM results WHERE (error IS NULL) <> (outcome IS NOT NULL)");
  split.step();
  if (split.i64(0) > 0)
    throw StoreError(path_ + ": schema upgrade to version 8: " + std::to_string(split.i64(0)) +
                     " result row(s) with an outcome and an error, or neither (first: campaign " +
                     std::to_string(split.i64(1)) + ", job " + std::to_string(split.i64(2)) + ")" + unchanged);
  Stmt rows(db_, ("SELECT campaign_id, job, canonical, " + result_columns() + " FROM results WHERE error IS NULL").c_str());
  while (rows.step()) {
    const std::string made = canonical_result(result_from_row(rows, 3));
    if (made != rows.text(2))
      throw StoreError(path_ + ": schema upgrade to version 8: the stored result text of campaign " +
                       std::to_string(rows.i64(0)) + ", job " + std::to_string(rows.i64(1)) + " (" + rows.text(2) +
                       ") is not the one its typed columns give (" + made + ")" + unchanged);
  }
  edit_table_text(detail::kSchemaV8Sql);
  Stmt left(db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'results' AND "
                 "instr(sql, 'CHECK ((error IS NULL) = (outcome IS NOT NULL))') = 0");
  left.step();
  if (left.i64(0) > 0)
    throw StoreError(path_ + ": schema upgrade to version 8: the CHECK constraint of results is not the one this "
                     "cafarm made (edited outside cafarm?)" + unchanged);
  exec("ALTER TABLE results DROP COLUMN canonical; PRAGMA user_version = 8");
}

void Store::fill_resolved_parameters() {
  // The campaigns stored before version 5 (schema_v5.sql), from their sweeps.
  Stmt campaigns(db_, "SELECT campaign_id, sweep_json FROM campaigns ORDER BY campaign_id");
  Stmt cond(db_, "UPDATE conditions SET parameters_json = ? WHERE campaign_id = ? AND condition_id = ?");
  Stmt logic(db_, "UPDATE logics SET kind = ?, parameters_json = ? WHERE campaign_id = ? AND logic_id = ?");
  while (campaigns.step()) {
    const std::int64_t id = campaigns.i64(0);
    Sweep sweep;
    try {
      sweep = sweep_from_json(campaigns.text(1));
    } catch (const std::exception& e) {
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": its stored sweep does not parse: " + e.what());
    }
    for (std::size_t i = 0; i < sweep.conditions.size(); ++i) {
      cond.bind(1, sweep.conditions[i].resolved_parameters().dump()).bind(2, id).bind(3, static_cast<std::int64_t>(i));
      cond.run();
    }
    for (std::size_t i = 0; i < sweep.logics.size(); ++i) {
      nlohmann::json resolved;
      try {
        resolved = sweep.resolved_logic(i);
      } catch (const std::exception&) {
        continue;  // a name this cafarm no longer knows: its row keeps NULL, not a guess
      }
      logic.bind(1, resolved.at("kind").get<std::string>()).bind(2, resolved.at("parameters").dump());
      logic.bind(3, id).bind(4, static_cast<std::int64_t>(i));
      logic.run();
    }
  }
}

}  // namespace cafarm::store
