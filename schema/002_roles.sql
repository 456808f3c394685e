-- Least-privilege roles. They are group roles (NOLOGIN): deployments create login roles that are
-- members, e.g.  CREATE ROLE robot7 LOGIN PASSWORD '...' IN ROLE relay_executor;
-- Roles are cluster-wide, so they are created only where absent; the grants are per database.
-- Several databases of one cluster may be migrated at once (tests do), so "create unless
-- present" must tolerate another session creating the role in between.
DO $$
DECLARE
    role_name text;
BEGIN
    FOREACH role_name IN ARRAY ARRAY['relay_writer', 'relay_executor', 'relay_analyst'] LOOP
        IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = role_name) THEN
            BEGIN
                EXECUTE format('CREATE ROLE %I NOLOGIN', role_name);
            EXCEPTION WHEN duplicate_object OR unique_violation THEN
                NULL;  -- created concurrently by another migration: what we wanted
            END;
        END IF;
    END LOOP;
END $$;

REVOKE ALL ON ALL TABLES IN SCHEMA public FROM PUBLIC;

-- The host computer: issues commands and records sensor and perception rows. It reads commands
-- and acks to continue its sequence and to measure latency, but never writes acks.
GRANT SELECT, INSERT ON commands, laser_points, laser_scans, detections TO relay_writer;
GRANT SELECT ON command_acks, motor_feedback TO relay_writer;

-- The robot: reads commands, writes exactly one ack per command and the motor feedback.
GRANT SELECT ON commands TO relay_executor;
GRANT SELECT, INSERT ON command_acks, motor_feedback TO relay_executor;

-- People querying the history.
GRANT SELECT ON commands, command_acks, laser_points, laser_scans, detections, motor_feedback,
    schema_migrations TO relay_analyst;

-- Which robot each executor login speaks for. A robot sees only its own commands and can ack
-- and report only as itself, enforced by row-level security rather than trusted to the client.
CREATE TABLE robot_logins (
    role_name  name    PRIMARY KEY,
    robot_id   integer NOT NULL
);
GRANT SELECT ON robot_logins TO relay_executor, relay_writer, relay_analyst;

ALTER TABLE commands ENABLE ROW LEVEL SECURITY;
ALTER TABLE command_acks ENABLE ROW LEVEL SECURITY;
ALTER TABLE motor_feedback ENABLE ROW LEVEL SECURITY;

CREATE POLICY commands_own_robot ON commands TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY acks_own_robot ON command_acks TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY feedback_own_robot ON motor_feedback TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));

CREATE POLICY commands_all ON commands TO relay_writer, relay_analyst USING (true) WITH CHECK (true);
CREATE POLICY acks_all ON command_acks TO relay_writer, relay_analyst USING (true);
CREATE POLICY feedback_all ON motor_feedback TO relay_writer, relay_analyst USING (true);
