-- cafarm campaign store, schema version 8: the upgrade from version 7.
--
-- No results.canonical (issue 14, items 1 and 3). The canonical result text
-- the digest hashes is made from the typed result columns whenever it is
-- needed (Store::digest, Store::stored_result: canonical_result() of the row
-- read back), so it is no longer stored beside them: it was about 600 of a
-- result row's ~900 bytes, and the coordinator made it for every result on
-- its hot path. The typed columns give the same text exactly: a REAL column
-- returns the double it was given, bit for bit, except -0.0 (SQLite writes an
-- integral REAL as an integer, so -0.0 comes back as 0.0), and run_job
-- gives no negative zero; a non-finite double, written "null" in the text,
-- is kept as inf or NULL and written "null" again.
--
-- A success is now told from a failure by its outcome (every result has one,
-- every failure has none) instead of by its text. Store::drop_result_text
-- checks, before this runs on a store with results, that every row's stored
-- text is the one its columns give and that every row meets the new CHECK;
-- otherwise the store is left unchanged. The CHECK's text is edited as
-- schema_v6.sql edits its CHECKs (Store::edit_table_text; SQLite cannot
-- ALTER a CHECK, and cannot drop a column a CHECK names), then the column is
-- dropped.
PRAGMA writable_schema = ON;
UPDATE sqlite_master
   SET sql = replace(sql, 'CHECK ((error IS NULL) = (canonical IS NOT NULL))',
                     'CHECK ((error IS NULL) = (outcome IS NOT NULL))')
 WHERE type = 'table' AND name = 'results';
PRAGMA writable_schema = OFF;
