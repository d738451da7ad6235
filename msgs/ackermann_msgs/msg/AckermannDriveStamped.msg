# A time-stamped AckermannDrive (wire-compatible with upstream ackermann_msgs).
std_msgs/Header          header
AckermannDrive  drive
