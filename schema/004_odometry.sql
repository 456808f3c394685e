-- Where the robot thinks it is: dead reckoning from the measured wheel speeds through the
-- Mecanum forward kinematics, in the odometry frame of the daemon's start (REP-103: x forward,
-- y left, theta counter-clockwise). One row per feedback period while the wheels report.
CREATE TABLE odometry (
    robot_id   integer          NOT NULL,
    "time"     timestamptz      NOT NULL,
    x_m        double precision NOT NULL,
    y_m        double precision NOT NULL,
    theta_rad  double precision NOT NULL,
    vx_mps     double precision NOT NULL,   -- body twist from the wheels at that moment
    vy_mps     double precision NOT NULL,
    wz_radps   double precision NOT NULL,
    PRIMARY KEY (robot_id, "time")
);

REVOKE ALL ON odometry FROM PUBLIC;
GRANT SELECT, INSERT ON odometry TO relay_executor;
GRANT SELECT ON odometry TO relay_writer, relay_analyst;

ALTER TABLE odometry ENABLE ROW LEVEL SECURITY;
CREATE POLICY odometry_own_robot ON odometry TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY odometry_all ON odometry TO relay_writer, relay_analyst USING (true);
