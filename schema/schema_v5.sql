-- cafarm campaign store, schema version 5: the upgrade from version 4.
--
-- What each logic and condition of a campaign ran with (issue 11). A logic is
-- a shorthand name ("CAS-30-500-TP"), a [[logics]] table or a plug-in; a
-- condition has its switches and, from version 5 on, any surveillance.* and
-- intruder.* parameter. The rows now keep them resolved, so a query can read
-- a campaign's parameters without the sweep file nor the code of the cafarm
-- that ran it:
--   logics.kind             none | baseline | deliberative | plugin
--   logics.parameters_json  the kind's every parameter, SI, as the job specs
--                           carry them (a shorthand resolved by its name; a
--                           plug-in: {"path", "sha256", "parameters"})
--   conditions.parameters_json  {"surveillance": {...}, "intruder": {...}}:
--                           the models' every parameter with the switches applied
-- The upgrade fills both for the campaigns already in the store from their
-- stored sweep (Store::migrate_older): the names of those logics resolve with
-- this cafarm's defaults, which cafarm_version says may differ from the
-- cafarm that ran them. Results, job specs and digests are unchanged.
ALTER TABLE logics ADD COLUMN kind TEXT;
ALTER TABLE logics ADD COLUMN parameters_json TEXT;
ALTER TABLE conditions ADD COLUMN parameters_json TEXT;

PRAGMA user_version = 5;
