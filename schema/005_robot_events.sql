-- Why the robot did what it did beyond single commands: its watchdogs stopping the wheels,
-- the database going away and coming back, drive faults, start and stop. Written by
-- relay-lower when the database is reachable; events from an outage are stored afterwards with
-- the time they happened.
CREATE TABLE robot_events (
    robot_id  integer     NOT NULL,
    "time"    timestamptz NOT NULL,
    event     text        NOT NULL CHECK (event IN ('started', 'stopped', 'lease_expired',
                                                    'database_lost', 'database_back',
                                                    'drive_fault', 'fault_reset')),
    detail    text        NOT NULL DEFAULT '',
    PRIMARY KEY (robot_id, "time", event, detail)
);

REVOKE ALL ON robot_events FROM PUBLIC;
GRANT SELECT, INSERT ON robot_events TO relay_executor;
GRANT SELECT ON robot_events TO relay_writer, relay_analyst;

ALTER TABLE robot_events ENABLE ROW LEVEL SECURITY;
CREATE POLICY events_own_robot ON robot_events TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY events_all ON robot_events TO relay_writer, relay_analyst USING (true);
