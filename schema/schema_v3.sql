-- cafarm campaign store, schema version 3: the upgrade from version 2 (a new
-- store runs schema_v1.sql, schema_v2.sql and this, in one transaction; an
-- older store opened for writing, or by `cafarm migrate`, runs the upgrades it
-- lacks). Results, views and digests are unchanged.

-- The cafarm that created the campaign: "<version> (git <commit>)", as
-- `cafarm --version` prints it (issue 12). NULL for campaigns made before version 3.
ALTER TABLE campaigns ADD COLUMN cafarm_version TEXT;

PRAGMA user_version = 3;
