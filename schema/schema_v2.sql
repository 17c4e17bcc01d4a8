-- cafarm campaign store, schema version 2: the upgrade from version 1
-- (schema_v1.sql). A new store runs schema_v1.sql then this file, in one
-- transaction; a version-1 store opened for writing (or by `cafarm migrate`)
-- runs this file alone. campaigns gains local_workers; the views are rebuilt:
--   * metrics: NULL (not 0) where a metric has no denominator; NM_res
--     (eq. 6.3.4) and the condition's field_of_regard, noise and noise_level;
--   * rates / wilson: every proportion as (metric, k, n) rows, the Wilson 95%
--     interval written once;
--   * emergency_counts / emergencies: the emergency-conditioned counts and
--     Pr(NM | E) of the thesis's Tables 6.4-6.5 (common/evaluation/metrics.hpp).

DROP VIEW IF EXISTS metrics;
DROP VIEW IF EXISTS outcome_counts;

-- How a campaign was started, so `resume` can carry on the same way: the
-- number of local worker processes `cafarm run` started beside its
-- coordinator (NULL: a standalone coordinator, or a version-1 campaign).
ALTER TABLE campaigns ADD COLUMN local_workers INTEGER CHECK (local_workers IS NULL OR local_workers >= 0);

-- One live coordinator per campaign: the holder's host, pid and a random
-- token, refreshed every few seconds; a second coordinator refuses while the
-- heartbeat is fresh (or the holder's process is alive on this host).
CREATE TABLE coordinator_locks (
  campaign_id  INTEGER PRIMARY KEY REFERENCES campaigns (campaign_id),
  host         TEXT    NOT NULL,
  pid          INTEGER NOT NULL,
  token        TEXT    NOT NULL,
  heartbeat_at REAL    NOT NULL   -- unix time [s]
);

-- The emergency conditions at the first alert (§6.3.1, eq. 6.3.1-6.3.3;
-- kEmergencyConditions): alerted runs with r_V < max_vertical_range_m,
-- r_H < max_horizontal_range_m and t_lin < max_time_to_cpa_s (1e300: no bound).
CREATE TABLE emergency_conditions (
  emergency_id           INTEGER PRIMARY KEY,
  name                   TEXT NOT NULL UNIQUE,
  max_vertical_range_m   REAL NOT NULL,
  max_horizontal_range_m REAL NOT NULL,
  max_time_to_cpa_s      REAL NOT NULL
);
INSERT INTO emergency_conditions VALUES
  (0, 'r_V<50ft,r_H<750ft', 50.0 * 0.3048, 750.0 * 0.3048, 1e300),
  (1, 'r_V<200ft,r_H<1000ft', 200.0 * 0.3048, 1000.0 * 0.3048, 1e300),
  (2, 'r_V<400ft,r_H<2000ft', 400.0 * 0.3048, 2000.0 * 0.3048, 1e300),
  (3, 'r_V<1300ft,r_H<2100ft', 1300.0 * 0.3048, 2100.0 * 0.3048, 1e300),
  (4, 't_lin<3s', 1e300, 1e300, 3.0),
  (5, 't_lin<6s', 1e300, 1e300, 6.0),
  (6, 't_lin<9s', 1e300, 1e300, 9.0),
  (7, 't_lin<15s', 1e300, 1e300, 15.0);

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
  count(r.job) AS n,
  coalesce(sum(r.outcome = 'CR'), 0) AS cr,
  coalesce(sum(r.outcome = 'CD'), 0) AS cd,
  coalesce(sum(r.outcome = 'FA'), 0) AS fa,
  coalesce(sum(r.outcome = 'MD'), 0) AS md,
  coalesce(sum(r.outcome = 'IN'), 0) AS "in",
  coalesce(sum(r.outcome = 'LA'), 0) AS la,
  coalesce(sum(r.outcome IN ('MD', 'IN', 'LA')), 0) AS nmac,
  coalesce(sum(r.outcome IN ('CD', 'FA', 'IN', 'LA')), 0) AS alerts,
  coalesce(sum(r.outcome IN ('CD', 'MD', 'LA')), 0) AS necessary_alerts,
  coalesce(sum(r.outcome IN ('LA', 'IN')), 0) AS nm_res,
  coalesce(sum(r.alert AND r.conflicts > 1), 0) AS secondary_conflicts,
  coalesce(sum(r.alert AND r.clear_of_conflict), 0) AS clear_of_conflict,
  coalesce(sum(CASE WHEN r.alert THEN r.feedback_availability ELSE 0.0 END), 0.0) AS sum_feedback_availability,
  coalesce(sum(CASE WHEN r.alert THEN r.feedback_error ELSE 0.0 END), 0.0) AS sum_feedback_error
FROM conditions AS c
JOIN logics AS l ON l.campaign_id = c.campaign_id
LEFT JOIN jobs AS j ON j.campaign_id = c.campaign_id AND j.condition_id = c.condition_id AND j.logic_id = l.logic_id
LEFT JOIN results AS r ON r.campaign_id = j.campaign_id AND r.job = j.job AND r.error IS NULL
GROUP BY c.campaign_id, c.condition_id, l.logic_id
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
  count(r.job) AS n,
  coalesce(sum(r.nmac), 0) AS nmac
FROM conditions AS c
JOIN logics AS l ON l.campaign_id = c.campaign_id
CROSS JOIN emergency_conditions AS e
LEFT JOIN jobs AS j ON j.campaign_id = c.campaign_id AND j.condition_id = c.condition_id AND j.logic_id = l.logic_id
LEFT JOIN results AS r ON r.campaign_id = j.campaign_id AND r.job = j.job AND r.error IS NULL AND r.alert
  AND r.first_alert_range_v_m < e.max_vertical_range_m AND r.first_alert_range_h_m < e.max_horizontal_range_m
  AND r.first_alert_tcpa_s < e.max_time_to_cpa_s
GROUP BY c.campaign_id, c.condition_id, l.logic_id, e.emergency_id
ORDER BY c.campaign_id, c.condition_id, l.logic_id, e.emergency_id;

-- Every proportion of the metrics as one (metric, k, n) row (eq. 4.2.1-4.2.3, 4.3.5-4.3.6):
-- rr = NM / NA, pr_nmac = NM / N, pr_ua = (FA + IN) / A, pr_sc = SC / A, pr_coc = CoC / A.
CREATE VIEW rates AS
SELECT o.campaign_id, o.condition_id, o.logic_id, m.metric,
  CASE m.metric WHEN 'rr' THEN o.nmac WHEN 'pr_nmac' THEN o.nmac WHEN 'pr_ua' THEN o.fa + o."in"
                WHEN 'pr_sc' THEN o.secondary_conflicts ELSE o.clear_of_conflict END AS k,
  CASE m.metric WHEN 'rr' THEN o.necessary_alerts WHEN 'pr_nmac' THEN o.n ELSE o.alerts END AS n
FROM outcome_counts AS o
CROSS JOIN (SELECT 'rr' AS metric UNION ALL SELECT 'pr_nmac' UNION ALL SELECT 'pr_ua'
            UNION ALL SELECT 'pr_sc' UNION ALL SELECT 'pr_coc') AS m;

-- The Wilson 95% interval (z = 1.959963984540054), in the operation order of
-- cafarm::wilson so that both give the same doubles; value and bounds are
-- NULL when n = 0. Where the interval has no value (RR above 1: induced NMACs
-- count in NM, not in NA) the bounds clamp to 0 and 1, as cafarm::wilson does.
CREATE VIEW wilson AS
SELECT campaign_id, condition_id, logic_id, kind, metric, k, n,
  CASE WHEN n > 0 THEN p END AS value,
  CASE WHEN n > 0 THEN max(0.0, coalesce((p + z2n / 2.0) / (1.0 + z2n)
                                          - z * sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n), 0.0)) END AS ci95_lo,
  CASE WHEN n > 0 THEN min(1.0, coalesce((p + z2n / 2.0) / (1.0 + z2n)
                                          + z * sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n), 1.0)) END AS ci95_hi
FROM (
  SELECT campaign_id, condition_id, logic_id, 'metric' AS kind, metric, k, n, 1.959963984540054 AS z,
         k * 1.0 / n AS p, 1.959963984540054 * 1.959963984540054 / n AS z2n
  FROM rates
  UNION ALL
  SELECT campaign_id, condition_id, logic_id, 'emergency', 'pr_nm_given_e:' || emergency, nmac, n, 1.959963984540054,
         nmac * 1.0 / n, 1.959963984540054 * 1.959963984540054 / n
  FROM emergency_counts
);

-- The thesis's metrics (§4.2.2, §4.3.2) with Wilson 95% intervals, the same
-- numbers and names as `cafarm simulate --json` (intervals as _ci95_lo/_ci95_hi).
CREATE VIEW metrics AS
SELECT
  o.campaign_id, o.condition, o.logic, o.field_of_regard, o.noise, o.noise_level,
  o.n, o.cr, o.cd, o.fa, o.md, o."in", o.la, o.nmac, o.alerts, o.necessary_alerts, o.nm_res,
  o.secondary_conflicts, o.clear_of_conflict,
  w.rr, w.rr_ci95_lo, w.rr_ci95_hi, w.pr_nmac, w.pr_nmac_ci95_lo, w.pr_nmac_ci95_hi,
  w.pr_ua, w.pr_ua_ci95_lo, w.pr_ua_ci95_hi, w.pr_sc, w.pr_sc_ci95_lo, w.pr_sc_ci95_hi,
  w.pr_coc, w.pr_coc_ci95_lo, w.pr_coc_ci95_hi,
  CASE WHEN o.alerts > 0 THEN o.sum_feedback_availability / o.alerts END AS e_ava,
  CASE WHEN o.alerts > 0 THEN o.sum_feedback_error / o.alerts END AS e_err
FROM outcome_counts AS o
JOIN (
  SELECT campaign_id, condition_id, logic_id,
    max(CASE WHEN metric = 'rr' THEN value END) AS rr,
    max(CASE WHEN metric = 'rr' THEN ci95_lo END) AS rr_ci95_lo,
    max(CASE WHEN metric = 'rr' THEN ci95_hi END) AS rr_ci95_hi,
    max(CASE WHEN metric = 'pr_nmac' THEN value END) AS pr_nmac,
    max(CASE WHEN metric = 'pr_nmac' THEN ci95_lo END) AS pr_nmac_ci95_lo,
    max(CASE WHEN metric = 'pr_nmac' THEN ci95_hi END) AS pr_nmac_ci95_hi,
    max(CASE WHEN metric = 'pr_ua' THEN value END) AS pr_ua,
    max(CASE WHEN metric = 'pr_ua' THEN ci95_lo END) AS pr_ua_ci95_lo,
    max(CASE WHEN metric = 'pr_ua' THEN ci95_hi END) AS pr_ua_ci95_hi,
    max(CASE WHEN metric = 'pr_sc' THEN value END) AS pr_sc,
    max(CASE WHEN metric = 'pr_sc' THEN ci95_lo END) AS pr_sc_ci95_lo,
    max(CASE WHEN metric = 'pr_sc' THEN ci95_hi END) AS pr_sc_ci95_hi,
    max(CASE WHEN metric = 'pr_coc' THEN value END) AS pr_coc,
    max(CASE WHEN metric = 'pr_coc' THEN ci95_lo END) AS pr_coc_ci95_lo,
    max(CASE WHEN metric = 'pr_coc' THEN ci95_hi END) AS pr_coc_ci95_hi
  FROM wilson
  WHERE kind = 'metric'
  GROUP BY campaign_id, condition_id, logic_id
) AS w USING (campaign_id, condition_id, logic_id)
ORDER BY o.campaign_id, o.condition_id, o.logic_id;

-- Tables 6.4-6.5: Pr(NM | E) per emergency condition, with its Wilson interval.
CREATE VIEW emergencies AS
SELECT e.campaign_id, e.condition, e.logic, e.emergency_id, e.emergency, e.n, e.nmac,
       w.value AS pr_nm_given_e, w.ci95_lo AS pr_nm_given_e_ci95_lo, w.ci95_hi AS pr_nm_given_e_ci95_hi
FROM emergency_counts AS e
JOIN wilson AS w ON w.campaign_id = e.campaign_id AND w.condition_id = e.condition_id AND w.logic_id = e.logic_id
                AND w.kind = 'emergency' AND w.metric = 'pr_nm_given_e:' || e.emergency
ORDER BY e.campaign_id, e.condition_id, e.logic_id, e.emergency_id;

PRAGMA user_version = 2;
