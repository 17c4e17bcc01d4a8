-- cafarm campaign store, schema version 9: the upgrade from version 8.
--
-- NULL where a run has no value (issue 27, item 2). A run without an alert
-- has no first alert, so no first-alert time and geometry, and no conflict
-- to clear or feedback to judge: clear_of_conflict, feedback_availability,
-- feedback_error, first_alert_s, first_alert_tcpa_s, first_alert_range_h_m
-- and first_alert_range_v_m are NULL for it (they were stored as the
-- placeholders JobResult holds, 1, 0, 0, -1, 0, 0 and 0, so that
-- avg(first_alert_tcpa_s) read 0 for every unalerted run as if measured).
-- cafarm::result_field_has_value is the rule; Store::write stores NULL by it.
--
-- The canonical result text the digest hashes is unchanged: a NULL of these
-- columns in a row without an alert is read back as that placeholder
-- (result_from_row), which the text writes as it always did, so every
-- digest, view and stored result stays what it was. Only a placeholder
-- becomes NULL: a row without an alert that holds another value keeps it.
-- The metric views read only the alerted rows of these columns.
UPDATE results SET clear_of_conflict = NULL WHERE error IS NULL AND alert = 0 AND clear_of_conflict = 1;
UPDATE results SET feedback_availability = NULL WHERE error IS NULL AND alert = 0 AND feedback_availability = 0.0;
UPDATE results SET feedback_error = NULL WHERE error IS NULL AND alert = 0 AND feedback_error = 0.0;
UPDATE results SET first_alert_s = NULL WHERE error IS NULL AND alert = 0 AND first_alert_s = -1.0;
UPDATE results SET first_alert_tcpa_s = NULL WHERE error IS NULL AND alert = 0 AND first_alert_tcpa_s = 0.0;
UPDATE results SET first_alert_range_h_m = NULL WHERE error IS NULL AND alert = 0 AND first_alert_range_h_m = 0.0;
UPDATE results SET first_alert_range_v_m = NULL WHERE error IS NULL AND alert = 0 AND first_alert_range_v_m = 0.0;

PRAGMA user_version = 9;
