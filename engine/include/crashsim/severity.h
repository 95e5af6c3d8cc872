// EN 1317 impact severity indices as pure functions of sampled series (uniform step dt, SI units).
// Series are CG accelerations in the vehicle frame without gravity (m/s^2) and yaw rate (rad/s).
#pragma once
#include <string>
#include <vector>

namespace crashsim {

// Acceleration Severity Index (EN 1317-1): max over time of
// sqrt((ax/12g)^2 + (ay/9g)^2 + (az/10g)^2) of 50 ms moving averages. Samples outside the series count as 0.
double asi(const std::vector<double>& ax, const std::vector<double>& ay, const std::vector<double>& az, double dt);

struct ThivParams {
  double flail_forward_m = 0.6;  // head to the front of the flail space
  double flail_lateral_m = 0.3;  // head to either side
  double head_x_m = 0.0, head_y_m = 0.0;  // head start relative to the CG, vehicle frame
};
struct ThivResult {
  double thiv_mps = 0.0;     // head speed relative to the vehicle when it reaches the flail-space boundary
  double t_contact_s = 0.0;  // from the first sample; past the series end if extrapolated
  bool contact_in_series = false;
};
// Theoretical Head Impact Velocity (EN 1317-1): a free head, at rest relative to the vehicle at the first
// sample, flies in a straight line while the vehicle moves (accelerations and yaw rate piecewise constant
// over each step). If the head is still inside at the end, the vehicle is taken as moving uniformly after.
ThivResult thiv(const std::vector<double>& ax, const std::vector<double>& ay, const std::vector<double>& yaw_rate,
                double dt, const ThivParams& p = {});

// Post-impact Head Deceleration (EN 1317-1:1998), m/s^2 (reported in g): max over windows starting at or after head
// contact of the resultant of the 10 ms moving averages of ax and ay. 0 when contact is after the series.
double phd_mps2(const std::vector<double>& ax, const std::vector<double>& ay, double dt, double t_contact_s);

// Impact severity level of EN 1317-2: "A" (ASI <= 1.0), "B" (<= 1.4), "C" (<= 1.9), each with THIV <= 33 km/h;
// "none" beyond.
std::string severity_class(double asi, double thiv_mps);

// Exit box of EN 1317-2: the wheel tracks must stay within A + vehicle width + 0.16 vehicle length of the
// traffic face for a distance B after the vehicle leaves the rail.
struct ExitBox {
  double a_m, b_m;
};
ExitBox exit_box(bool car);  // car: A 2.2 m, B 10 m; other vehicles: A 4.4 m, B 20 m
double exit_box_width_m(const ExitBox& box, double vehicle_length_m, double vehicle_width_m);

}  // namespace crashsim
