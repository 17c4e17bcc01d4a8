-- cafarm campaign store, schema version 7: the upgrade from version 6.
--
-- Campaign parts (issue 14, item 3: a campaign bigger than one coordinator).
-- A campaign made with `cafarm run --part K/N` holds only part K of N of its
-- sweep: the encounters [floor((K-1) E / N), floor(K E / N)) of every
-- (condition, logic), E = encounter_count (cafarm::CampaignPart). Its jobs
-- keep the whole campaign's numbers (jobs.job), its job_count stays the
-- sweep's, and only the part's encounters and jobs have rows. `cafarm merge`
-- joins the parts' stores into one whole campaign. NULL: a whole campaign.
ALTER TABLE campaigns ADD COLUMN part INTEGER;
ALTER TABLE campaigns ADD COLUMN parts INTEGER;

PRAGMA user_version = 7;
