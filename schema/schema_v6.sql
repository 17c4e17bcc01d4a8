-- cafarm campaign store, schema version 6: the upgrade from version 5.
--
-- The same constraints, written without IN lists (issue 14, item 3). SQLite
-- checks `x IN ('a', 'b', ...)` by building a temporary b-tree each time a
-- statement runs, which was a third of the cost of the coordinator's per-job
-- statements (UPDATE jobs, INSERT INTO results); `x = 'a' OR x = 'b' OR ...`
-- admits exactly the same values, NULL included. SQLite cannot ALTER a
-- CHECK constraint; for a change that every stored row already satisfies,
-- its documented way (https://www.sqlite.org/lang_altertable.html, "Making
-- Other Kinds Of Table Schema Changes") edits the table's CREATE text, and
-- Store::migrate_older then increments schema_version so that every
-- connection reads the new text. Results, job states and digests are unchanged.
PRAGMA writable_schema = ON;
UPDATE sqlite_master
   SET sql = replace(sql, 'CHECK (state IN (''pending'', ''leased'', ''done'', ''failed''))',
                     'CHECK (state = ''pending'' OR state = ''leased'' OR state = ''done'' OR state = ''failed'')')
 WHERE type = 'table' AND name = 'jobs';
UPDATE sqlite_master
   SET sql = replace(sql, 'CHECK (outcome IN (''CR'', ''CD'', ''FA'', ''MD'', ''IN'', ''LA''))',
                     'CHECK (outcome = ''CR'' OR outcome = ''CD'' OR outcome = ''FA'' OR outcome = ''MD'' OR outcome = ''IN'' OR outcome = ''LA'')')
 WHERE type = 'table' AND name = 'results';
UPDATE sqlite_master
   SET sql = replace(sql, 'CHECK (state IN (''idle'', ''busy'', ''stopping'', ''left'', ''lost''))',
                     'CHECK (state = ''idle'' OR state = ''busy'' OR state = ''stopping'' OR state = ''left'' OR state = ''lost'')')
 WHERE type = 'table' AND name = 'workers';
PRAGMA writable_schema = OFF;

PRAGMA user_version = 6;
