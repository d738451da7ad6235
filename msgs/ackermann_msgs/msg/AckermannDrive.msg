# Drive command for a car with Ackermann (front-wheel) steering.
# Wire-compatible with the upstream ackermann_msgs/AckermannDrive (same fields, same md5sum);
# Debian ships no ackermann_msgs, so project4 builds this definition itself.
# steering_angle: angle of a virtual wheel at the centre of the front axle, positive left [rad].
# speed etc. are measured at the centre of the rear axle; a negative speed means reverse.
float32 steering_angle          # [rad]
float32 steering_angle_velocity # [rad/s], 0 = as fast as possible
float32 speed                   # [m/s]
float32 acceleration            # [m/s^2], 0 = as fast as possible
float32 jerk                    # [m/s^3], 0 = as fast as possible
