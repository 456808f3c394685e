-- The write benchmark's own tables (relay-db bench writes), so that it runs as a host login
-- (relay_writer) instead of the owner and can empty them freely without touching recorded
-- history. They are created here, by the owner, rather than by the benchmark: a writer gets
-- USAGE and the table privileges it needs, never CREATE, and no login ends up owning them. They
-- copy the laser tables' columns, keys and checks as they are at this migration.
CREATE SCHEMA IF NOT EXISTS relay_bench;
CREATE TABLE IF NOT EXISTS relay_bench.laser_points (LIKE public.laser_points INCLUDING ALL);
CREATE TABLE IF NOT EXISTS relay_bench.laser_scans (LIKE public.laser_scans INCLUDING ALL);

REVOKE ALL ON SCHEMA relay_bench FROM PUBLIC;
GRANT USAGE ON SCHEMA relay_bench TO relay_writer;
GRANT SELECT, INSERT, TRUNCATE ON relay_bench.laser_points, relay_bench.laser_scans TO relay_writer;
