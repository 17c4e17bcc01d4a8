-- cafarm campaign store, schema version 4: the upgrade from version 3 (a new
-- store runs schema_v1.sql .. schema_v4.sql in one transaction; an older store
-- opened for writing, or by `cafarm migrate`, runs the upgrades it lacks).
--
-- The store answers at scale (issue 14). The views outcome_counts and
-- emergency_counts (and so rates, wilson, metrics and emergencies) used to
-- aggregate the results on every query: 6 to 80 s at 10^6 results. They now
-- read per-(campaign, condition, logic) totals, kept in the transaction that
-- stores the results: Store::write adds each new result (cafarm::OutcomeCounts,
-- the counts `cafarm simulate` keeps), Store::retry_failed takes out the failed
-- results it deletes. Not triggers on results: they added 5 us to each
-- result's 14 us insert, adding in Store::write under 1 us of its 33 us
-- (docs/farm.md), and the coordinator's write is the farm's hot path.
-- Store::inconsistencies compares the totals with the results (the
-- *_from_results views), so a store edited outside cafarm is not reported
-- from stale totals. The views keep their columns and values; results and
-- digests are unchanged.

-- One row per (campaign, condition, logic), made with zeros with the campaign.
-- results, sum_elapsed_s: every stored result (failed ones too) and its
-- run_job time [s], for `cafarm status`; n .. sum_feedback_error: the
-- successful results, as outcome_counts shows them. A sum is the running sum
-- in the order the results arrived: out of job order, its last bits may
-- differ from a sum in job order.
CREATE TABLE result_totals (
  campaign_id               INTEGER NOT NULL REFERENCES campaigns (campaign_id),
  condition_id              INTEGER NOT NULL,
  logic_id                  INTEGER NOT NULL,
  results                   INTEGER NOT NULL DEFAULT 0,
  sum_elapsed_s             REAL    NOT NULL DEFAULT 0.0,
  n                         INTEGER NOT NULL DEFAULT 0,
  cr                        INTEGER NOT NULL DEFAULT 0,
  cd                        INTEGER NOT NULL DEFAULT 0,
  fa                        INTEGER NOT NULL DEFAULT 0,
  md                        INTEGER NOT NULL DEFAULT 0,
  "in"                      INTEGER NOT NULL DEFAULT 0,
  la                        INTEGER NOT NULL DEFAULT 0,
  secondary_conflicts       INTEGER NOT NULL DEFAULT 0,
  clear_of_conflict         INTEGER NOT NULL DEFAULT 0,
  sum_feedback_availability REAL    NOT NULL DEFAULT 0.0,
  sum_feedback_error        REAL    NOT NULL DEFAULT 0.0,
  PRIMARY KEY (campaign_id, condition_id, logic_id)
) WITHOUT ROWID;

-- One row per (campaign, condition, logic, emergency condition), made with
-- zeros with the campaign: the alerted successful results in it (E) and
-- their NMACs (NM and E).
CREATE TABLE emergency_totals (
  campaign_id  INTEGER NOT NULL REFERENCES campaigns (campaign_id),
  condition_id INTEGER NOT NULL,
  logic_id     INTEGER NOT NULL,
  emergency_id INTEGER NOT NULL REFERENCES emergency_conditions (emergency_id),
  n            INTEGER NOT NULL DEFAULT 0,
  nmac         INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (campaign_id, condition_id, logic_id, emergency_id)
) WITHOUT ROWID;

-- The totals as the stored results give them (the aggregation of version 2's
-- views; seconds at 10^6 results), one row per group with a result: for the
-- upgrade below and for Store::inconsistencies.
CREATE VIEW result_totals_from_results AS
SELECT
  r.campaign_id AS campaign_id,
  j.condition_id AS condition_id,
  j.logic_id AS logic_id,
  count(*) AS results,
  sum(r.elapsed_s) AS sum_elapsed_s,
  coalesce(sum(r.error IS NULL), 0) AS n,
  coalesce(sum(r.error IS NULL AND r.outcome = 'CR'), 0) AS cr,
  coalesce(sum(r.error IS NULL AND r.outcome = 'CD'), 0) AS cd,
  coalesce(sum(r.error IS NULL AND r.outcome = 'FA'), 0) AS fa,
  coalesce(sum(r.error IS NULL AND r.outcome = 'MD'), 0) AS md,
  coalesce(sum(r.error IS NULL AND r.outcome = 'IN'), 0) AS "in",
  coalesce(sum(r.error IS NULL AND r.outcome = 'LA'), 0) AS la,
  coalesce(sum(r.error IS NULL AND r.alert AND r.conflicts > 1), 0) AS secondary_conflicts,
  coalesce(sum(r.error IS NULL AND r.alert AND r.clear_of_conflict), 0) AS clear_of_conflict,
  coalesce(sum(CASE WHEN r.error IS NULL AND r.alert THEN r.feedback_availability ELSE 0.0 END), 0.0)
    AS sum_feedback_availability,
  coalesce(sum(CASE WHEN r.error IS NULL AND r.alert THEN r.feedback_error ELSE 0.0 END), 0.0) AS sum_feedback_error
FROM results AS r
JOIN jobs AS j ON j.campaign_id = r.campaign_id AND j.job = r.job
GROUP BY r.campaign_id, j.condition_id, j.logic_id;

CREATE VIEW emergency_totals_from_results AS
SELECT
  r.campaign_id AS campaign_id,
  j.condition_id AS condition_id,
  j.logic_id AS logic_id,
  e.emergency_id AS emergency_id,
  count(*) AS n,
  coalesce(sum(r.nmac), 0) AS nmac
FROM results AS r
JOIN jobs AS j ON j.campaign_id = r.campaign_id AND j.job = r.job
JOIN emergency_conditions AS e
  ON r.error IS NULL AND r.alert AND r.first_alert_range_v_m < e.max_vertical_range_m
  AND r.first_alert_range_h_m < e.max_horizontal_range_m AND r.first_alert_tcpa_s < e.max_time_to_cpa_s
GROUP BY r.campaign_id, j.condition_id, j.logic_id, e.emergency_id;

-- The totals of the campaigns already in the store.
INSERT INTO result_totals (campaign_id, condition_id, logic_id)
SELECT c.campaign_id, c.condition_id, l.logic_id FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id;
INSERT INTO emergency_totals (campaign_id, condition_id, logic_id, emergency_id)
SELECT c.campaign_id, c.condition_id, l.logic_id, e.emergency_id
FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id CROSS JOIN emergency_conditions AS e;
UPDATE result_totals SET
  results = s.results, sum_elapsed_s = s.sum_elapsed_s, n = s.n, cr = s.cr, cd = s.cd, fa = s.fa, md = s.md,
  "in" = s."in", la = s.la, secondary_conflicts = s.secondary_conflicts, clear_of_conflict = s.clear_of_conflict,
  sum_feedback_availability = s.sum_feedback_availability, sum_feedback_error = s.sum_feedback_error
FROM result_totals_from_results AS s
WHERE result_totals.campaign_id = s.campaign_id AND result_totals.condition_id = s.condition_id
  AND result_totals.logic_id = s.logic_id;
UPDATE emergency_totals SET n = s.n, nmac = s.nmac
FROM emergency_totals_from_results AS s
WHERE emergency_totals.campaign_id = s.campaign_id AND emergency_totals.condition_id = s.condition_id
  AND emergency_totals.logic_id = s.logic_id AND emergency_totals.emergency_id = s.emergency_id;

-- Version 2's views with the same columns and values, read from the totals.
DROP VIEW outcome_counts;
DROP VIEW emergency_counts;

-- Outcome counts per (campaign, condition, logic), in sweep order; failed jobs are left out.
CREATE VIEW outcome_counts AS
SELECT
  c.campaign_id AS campaign_id,
  c.condition_id AS condition_id,
  l.logic_id AS logic_id,
  c.name AS condition,
  l.name AS logic,
  c.field_of_regard AS field_of_regard,
  c.noise AS noise,
  c.noise_level AS noise_level,
  t.n AS n,
  t.cr AS cr,
  t.cd AS cd,
  t.fa AS fa,
  t.md AS md,
  t."in" AS "in",
  t.la AS la,
  t.md + t."in" + t.la AS nmac,
  t.cd + t.fa + t."in" + t.la AS alerts,
  t.cd + t.md + t.la AS necessary_alerts,
  t.la + t."in" AS nm_res,
  t.secondary_conflicts AS secondary_conflicts,
  t.clear_of_conflict AS clear_of_conflict,
  t.sum_feedback_availability AS sum_feedback_availability,
  t.sum_feedback_error AS sum_feedback_error
FROM conditions AS c
JOIN logics AS l ON l.campaign_id = c.campaign_id
JOIN result_totals AS t ON t.campaign_id = c.campaign_id AND t.condition_id = c.condition_id AND t.logic_id = l.logic_id
ORDER BY c.campaign_id, c.condition_id, l.logic_id;

-- Alerted runs per emergency condition at the first alert (E) and their NMACs (NM and E).
CREATE VIEW emergency_counts AS
SELECT
  c.campaign_id AS campaign_id,
  c.condition_id AS condition_id,
  l.logic_id AS logic_id,
  e.emergency_id AS emergency_id,
  c.name AS condition,
  l.name AS logic,
  e.name AS emergency,
  t.n AS n,
  t.nmac AS nmac
FROM conditions AS c
JOIN logics AS l ON l.campaign_id = c.campaign_id
CROSS JOIN emergency_conditions AS e
JOIN emergency_totals AS t ON t.campaign_id = c.campaign_id AND t.condition_id = c.condition_id
  AND t.logic_id = l.logic_id AND t.emergency_id = e.emergency_id
ORDER BY c.campaign_id, c.condition_id, l.logic_id, e.emergency_id;

PRAGMA user_version = 4;
