#include "hw/program_execution.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::hw {
namespace {

using kinematics::Joints;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Samples of a blend's arc length (τ = k / kArcSamples).
constexpr int kArcSamples = 64;
// Two times closer than this are one instant.
constexpr double kSameTimeS = 1e-9;
// Directions this close (|d₁ × d₂|) are one line.
constexpr double kCollinear = 1e-9;
// A movej's nominal joint acceleration: a joint's maximum speed per this.
constexpr double kJointRampS = 0.5;

// A piece of a run's path with its trapezoid: a line of a movel, a blend
// between two, or a movej.
struct Piece {
  enum class Type : std::uint8_t { kLine, kBlend, kJoint };
  Type type = Type::kLine;
  std::uint32_t move = 0;     // kLine/kJoint: move j; kBlend: the corner target
  double u0 = 0.0, u1 = 1.0;  // kLine: fractions of move j's line
  std::uint32_t blend = 0;    // kBlend: into the timeline's blends
  double length = 0.0;        // pseudo-length: max(path, turn · tvel / rvel)
  double cap = 0.0, accel = 0.0, decel = 0.0;
  // The trapezoid: end speeds, plateau, phase durations and lengths; where
  // the piece starts in the run (time and pseudo-length).
  double va = 0.0, vb = 0.0, vp = 0.0, t1 = 0.0, tc = 0.0, t3 = 0.0;
  double d1 = 0.0, dc = 0.0, t_start = 0.0;
  double duration() const { return t1 + tc + t3; }
  // Pseudo-length travelled x s into the piece.
  double PathInto(double x) const {
    double ds;
    if (x < t1) {
      ds = va * x + 0.5 * accel * x * x;
    } else if ((x -= t1) < tc) {
      ds = d1 + vp * x;
    } else {
      x = std::min(x - tc, t3);
      ds = d1 + dc + vp * x - 0.5 * decel * x * x;
    }
    return std::clamp(ds, 0.0, length);
  }
  // The time (s into the piece) at which pseudo-length x is reached.
  double TimeAt(double x) const {
    if (x <= d1)
      return accel > 0 ? (-va + std::sqrt(va * va + 2.0 * accel * x)) / accel
                       : 0.0;
    if (x <= d1 + dc) return t1 + (x - d1) / vp;
    const double y = std::min(x - d1 - dc, length - d1 - dc);
    return t1 + tc +
           (vp - std::sqrt(std::max(0.0, vp * vp - 2.0 * decel * y))) / decel;
  }
};

// A blend's curve: the leave point, the corner, the reach point, the
// orientations at its ends, its distances, where it passes the corner and
// its arc length at τ = k / kArcSamples (held for blends only: a line's
// piece is a fifth of this).
struct Blend {
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d p1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d p2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r0 = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond r1 = Eigen::Quaterniond::Identity();
  double leave = 0.0, reach = 0.0, tau_pass = 0.5;
  std::array<double, kArcSamples + 1> arc{};
};

// A run: moves from rest to rest. It ends at target `end`.
struct Run {
  std::size_t first_piece = 0, end_piece = 0;
  std::size_t end = 0;
  double t_start = 0.0, duration = 0.0;
};

// Where an arm is at a time.
struct ArmState {
  Eigen::Isometry3d X_BT = Eigen::Isometry3d::Identity();  // Cartesian pieces
  Joints q = Joints::Zero();  // kJoint pieces, or at rest
  bool at_rest = true;
  bool joint = false;  // q is the joints (a movej, or at rest)
  std::uint32_t move = 0;
  double fraction = 1.0;
  long piece = -1;  // in a line piece: its index (the line-off check)
};

Eigen::Quaterniond RotationOf(const Eigen::Isometry3d& X) {
  return Eigen::Quaterniond(X.linear()).normalized();
}

double Angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

// Speeds at the piece ends (forward and backward passes), then each piece's
// trapezoid with its own acceleration and deceleration.
void Profile(std::span<Piece> pieces, double t0) {
  const std::size_t n = pieces.size();
  if (n == 0) return;
  std::vector<double> v(n + 1, 0.0);
  for (std::size_t k = 1; k < n; ++k)
    v[k] = std::min(pieces[k - 1].cap, pieces[k].cap);
  for (std::size_t k = 0; k < n; ++k)
    v[k + 1] = std::min(
        v[k + 1],
        std::sqrt(v[k] * v[k] + 2.0 * pieces[k].accel * pieces[k].length));
  for (std::size_t k = n; k-- > 0;)
    v[k] = std::min(v[k], std::sqrt(v[k + 1] * v[k + 1] +
                                    2.0 * pieces[k].decel * pieces[k].length));
  double t = t0;
  for (std::size_t k = 0; k < n; ++k) {
    Piece& g = pieces[k];
    const double a = g.accel, d = g.decel, L = g.length;
    g.va = v[k];
    g.vb = v[k + 1];
    double vp = std::sqrt(
        (2.0 * a * d * L + d * g.va * g.va + a * g.vb * g.vb) / (a + d));
    vp = std::max({std::min(g.cap, vp), g.va, g.vb});
    g.vp = vp;
    g.d1 = (vp * vp - g.va * g.va) / (2.0 * a);
    const double d3 = (vp * vp - g.vb * g.vb) / (2.0 * d);
    g.dc = std::max(0.0, L - g.d1 - d3);
    g.t1 = (vp - g.va) / a;
    g.tc = vp > 0 ? g.dc / vp : 0.0;
    g.t3 = (vp - g.vb) / d;
    g.t_start = t;
    t += g.duration();
  }
}

class ArmTimeline {
 public:
  ArmTimeline(const ArmProgram& arm, const ExecutionLimits& limits,
              const char* who)
      : arm_(arm), who_(who) {
    const std::size_t n = arm.moves.size();
    const double A = limits.accel_mm_per_s2;
    p_.resize(n);
    r_.resize(n);
    L_.assign(n, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      p_[j] = arm.moves[j].X_BT.translation();
      r_[j] = RotationOf(arm.moves[j].X_BT);
      if (j > 0) L_[j] = (p_[j] - p_[j - 1]).norm();
      const MoveDescriptor& m = arm.moves[j].mdesc;
      if (!(m.accel > 0 && m.decel > 0 && m.vel > 0 && m.tvel_mm_per_s > 0 &&
            m.rvel_deg_per_s > 0) ||
          !std::isfinite(m.accel + m.decel + m.vel + m.tvel_mm_per_s +
                         m.rvel_deg_per_s + m.leave_mm + m.reach_mm) ||
          m.leave_mm < 0 || m.reach_mm < 0) {
        throw InvalidArgument(
            who_, std::string(who_) + " move " + std::to_string(j) +
                      ": its mdesc's speeds, accelerations and blend "
                      "distances must be finite, the speeds > 0");
      }
    }
    // Where the arm stops: the end, a stop or a handshake, blend off, a movej
    // on either side, a corner with no blend distance.
    std::vector<char> stop(n, 0);
    std::vector<char> blend(n, 0);  // a blend curve at corner j
    for (std::size_t j = 1; j < n; ++j) {
      const ProgramMove& m = arm.moves[j];
      bool s =
          j + 1 == n || m.stop || !m.linear || !arm.moves[j + 1].linear ||
          m.mdesc.blend == BlendKind::kOff ||
          std::binary_search(arm.sync_after.begin(), arm.sync_after.end(), j);
      if (!s) {
        const double la = L_[j], lb = L_[j + 1];
        const bool lines = la > 0 && lb > 0;
        const Eigen::Vector3d da = lines ? Dir(j) : Eigen::Vector3d::Zero();
        const Eigen::Vector3d db = lines ? Dir(j + 1) : Eigen::Vector3d::Zero();
        const bool collinear =
            lines && da.cross(db).norm() < kCollinear && da.dot(db) > 0;
        const double leave = std::min(m.mdesc.leave_mm, 0.5 * la);
        const double reach = std::min(m.mdesc.reach_mm, 0.5 * lb);
        if (!collinear) {
          if (lines && leave > 0 && reach > 0)
            blend[j] = 1;
          else
            s = true;
        }
      }
      stop[j] = s;
    }
    // The runs and their pieces.
    std::size_t a = 1;
    double t = 0.0;
    for (std::size_t j = 1; j < n; ++j) {
      if (!stop[j]) continue;
      Run run;
      run.first_piece = pieces_.size();
      run.end = j;
      run.t_start = t;
      if (!arm.moves[j].linear) {
        AddJoint(j);
      } else {
        for (std::size_t k = a; k <= j; ++k) {
          const MoveDescriptor& m = arm.moves[k].mdesc;
          const double u0 =
              k > a && blend[k - 1] ? Leave(k - 1, false) / L_[k] : 0.0;
          const double u1 = blend[k] ? 1.0 - Leave(k, true) / L_[k] : 1.0;
          AddLine(k, u0, u1, m, A);
          if (k < j && blend[k]) AddBlend(k, A);
        }
      }
      run.end_piece = pieces_.size();
      Profile(std::span<Piece>(pieces_).subspan(
                  run.first_piece, run.end_piece - run.first_piece),
              0.0);
      for (std::size_t k = run.first_piece; k < run.end_piece; ++k)
        run.duration += pieces_[k].duration();
      t += run.duration;
      runs_.push_back(run);
      a = j + 1;
    }
  }

  std::vector<Run>& runs() { return runs_; }
  const std::vector<Run>& runs() const { return runs_; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  const Eigen::Vector3d& target(std::size_t j) const { return p_[j]; }

  // The time (relative to its run's start) the arm passes target p inside
  // run r (p < the run's end: a corner of the run).
  double PassTime(const Run& run, std::size_t p) const {
    for (std::size_t k = run.first_piece; k < run.end_piece; ++k) {
      const Piece& g = pieces_[k];
      if (g.type == Piece::Type::kBlend && g.move == p) {
        const Blend& b = blends_[g.blend];
        const double x =
            g.length * Interp(b.arc, b.tau_pass) / b.arc[kArcSamples];
        return g.t_start + g.TimeAt(x);
      }
      if (g.type == Piece::Type::kLine && g.move == p && g.u1 == 1.0)
        return g.t_start + g.duration();
    }
    throw std::logic_error("ArmTimeline: target not in run");
  }

  // The arm's state at time t (s), its runs' start times set.
  ArmState At(double t) {
    ArmState s;
    const std::vector<Run>& runs = runs_;
    if (runs.empty() || t <= runs.front().t_start) {
      Rest(0, &s);
      return s;
    }
    while (hint_ + 1 < runs.size() && runs[hint_ + 1].t_start <= t) ++hint_;
    while (hint_ > 0 && runs[hint_].t_start > t) --hint_;
    const Run& run = runs[hint_];
    const double x = t - run.t_start;
    if (x >= run.duration) {
      Rest(run.end, &s);
      return s;
    }
    std::size_t k = run.first_piece;
    while (k + 1 < run.end_piece && pieces_[k + 1].t_start <= x) ++k;
    const Piece& g = pieces_[k];
    const double along = g.PathInto(x - g.t_start);
    const double f = g.length > 0 ? along / g.length : 1.0;
    s.at_rest = false;
    switch (g.type) {
      case Piece::Type::kJoint: {
        const std::uint32_t j = g.move;
        s.joint = true;
        s.q = arm_.moves[j - 1].q + f * (arm_.moves[j].q - arm_.moves[j - 1].q);
        s.move = j;
        s.fraction = f;
        break;
      }
      case Piece::Type::kLine: {
        const std::uint32_t j = g.move;
        const double u = g.u0 + f * (g.u1 - g.u0);
        s.X_BT.linear() = r_[j - 1].slerp(u, r_[j]).toRotationMatrix();
        s.X_BT.translation() = p_[j - 1] + u * (p_[j] - p_[j - 1]);
        s.move = j;
        s.fraction = u;
        s.piece = static_cast<long>(k);
        break;
      }
      case Piece::Type::kBlend: {
        const Blend& b = blends_[g.blend];
        const double tau = InverseArc(b.arc, f * b.arc[kArcSamples]);
        s.X_BT.linear() = b.r0.slerp(tau, b.r1).toRotationMatrix();
        s.X_BT.translation() = BlendPoint(b.p0, b.p1, b.p2, tau);
        const std::uint32_t p = g.move;
        if (tau <= b.tau_pass) {
          s.move = p;
          s.fraction =
              1.0 - b.leave *
                        (1.0 - (b.tau_pass > 0 ? tau / b.tau_pass : 1.0)) /
                        L_[p];
        } else {
          s.move = p + 1;
          s.fraction =
              b.reach * (tau - b.tau_pass) / (1.0 - b.tau_pass) / L_[p + 1];
        }
        break;
      }
    }
    return s;
  }

  // The joints of state `s`, solved on its move's target's branch nearest
  // `prev`.
  Joints JointsOf(const ArmState& s, const Joints& prev, double t) {
    if (s.joint) return s.q;
    const ProgramMove& m = arm_.moves[s.move];
    const Eigen::Isometry3d X_BF = s.X_BT * m.X_FT.inverse();
    kinematics::SelectOptions opt;
    opt.config = kinematics::ConfigurationOf(arm_.model, m.q);
    opt.wrist_hold_rad = 0.0;
    kinematics::Selection sel;
    if (!kinematics::InverseKinematicsNearest(arm_.model, X_BF, prev, opt, &ik_,
                                              &sel)) {
      throw Infeasible(
          who_, std::string("the ") + who_ +
                    "'s setpoint at t = " + FormatNumber(t) +
                    " s on its move to target " + std::to_string(s.move) +
                    " is out of reach or outside the joint limits on its "
                    "target's configuration " +
                    kinematics::ToString(*opt.config));
    }
    return sel.q;
  }

  // Distance of the TCP at joints q from move j's line (mm).
  double LineOff(const Joints& q, std::uint32_t j) const {
    const Eigen::Vector3d x =
        (kinematics::ForwardKinematics(arm_.model, q) * arm_.moves[j].X_FT)
            .translation();
    if (L_[j] == 0) return (x - p_[j]).norm();
    return (x - p_[j - 1]).cross(Dir(j)).norm();
  }

 private:
  Eigen::Vector3d Dir(std::size_t j) const {
    return (p_[j] - p_[j - 1]) / L_[j];
  }
  // The blend distances at corner p: leave on move p's line, reach on move
  // p + 1's (both from move p's mdesc, at most half of each line).
  double Leave(std::size_t p, bool leave) const {
    const MoveDescriptor& m = arm_.moves[p].mdesc;
    return leave ? std::min(m.leave_mm, 0.5 * L_[p])
                 : std::min(m.reach_mm, 0.5 * L_[p + 1]);
  }
  double TurnScale(const MoveDescriptor& m) const {
    return m.tvel_mm_per_s / (m.rvel_deg_per_s * kRadPerDeg);
  }
  void AddLine(std::size_t j, double u0, double u1, const MoveDescriptor& m,
               double A) {
    Piece g;
    g.type = Piece::Type::kLine;
    g.move = static_cast<std::uint32_t>(j);
    g.u0 = u0;
    g.u1 = u1;
    const double turn = (u1 - u0) * Angle(r_[j - 1], r_[j]);
    g.length = std::max((u1 - u0) * L_[j], turn * TurnScale(m));
    if (!(g.length > 0)) return;
    g.cap = m.tvel_mm_per_s;
    g.accel = m.accel * A;
    g.decel = m.decel * A;
    pieces_.push_back(g);
  }
  void AddBlend(std::size_t p, double A) {
    const MoveDescriptor& m = arm_.moves[p].mdesc;
    const MoveDescriptor& n = arm_.moves[p + 1].mdesc;
    Piece g;
    g.type = Piece::Type::kBlend;
    g.move = static_cast<std::uint32_t>(p);
    Blend b;
    b.leave = Leave(p, true);
    b.reach = Leave(p, false);
    b.tau_pass = b.leave / (b.leave + b.reach);
    b.p1 = p_[p];
    b.p0 = p_[p] - b.leave * Dir(p);
    b.p2 = p_[p] + b.reach * Dir(p + 1);
    b.r0 = r_[p - 1].slerp(1.0 - b.leave / L_[p], r_[p]);
    b.r1 = r_[p].slerp(b.reach / L_[p + 1], r_[p + 1]);
    double kappa = 0.0;
    Eigen::Vector3d prev = b.p0;
    for (int i = 0; i <= kArcSamples; ++i) {
      const double tau = static_cast<double>(i) / kArcSamples;
      const Eigen::Vector3d at = BlendPoint(b.p0, b.p1, b.p2, tau);
      b.arc[i] = i == 0 ? 0.0 : b.arc[i - 1] + (at - prev).norm();
      prev = at;
      const Eigen::Vector3d d1 =
          2.0 * (1.0 - tau) * (b.p1 - b.p0) + 2.0 * tau * (b.p2 - b.p1);
      const Eigen::Vector3d d2 = 2.0 * (b.p2 - 2.0 * b.p1 + b.p0);
      const double speed = d1.norm();
      if (speed > 0)
        kappa = std::max(kappa, d1.cross(d2).norm() / std::pow(speed, 3));
    }
    const double turn = Angle(b.r0, b.r1);
    g.blend = static_cast<std::uint32_t>(blends_.size());
    g.length = std::max(b.arc[kArcSamples],
                        turn * std::min(TurnScale(m), TurnScale(n)));
    g.cap = std::min(m.tvel_mm_per_s, n.tvel_mm_per_s);
    g.accel = std::min(m.accel, n.accel) * A;
    g.decel = std::min(m.decel, n.decel) * A;
    // Through the curve at most √(a·r), r its tightest radius.
    if (kappa > 0) g.cap = std::min(g.cap, std::sqrt(g.accel / kappa));
    blends_.push_back(b);
    pieces_.push_back(g);
  }
  void AddJoint(std::size_t j) {
    const Joints dq = arm_.moves[j].q - arm_.moves[j - 1].q;
    const MoveDescriptor& m = arm_.moves[j].mdesc;
    Piece g;
    g.type = Piece::Type::kJoint;
    g.move = static_cast<std::uint32_t>(j);
    g.length = 1.0;
    g.cap = g.accel = g.decel = std::numeric_limits<double>::infinity();
    bool moves = false;
    for (int i = 0; i < 6; ++i) {
      const double d = std::abs(dq[i]);
      if (!(d > 1e-12)) continue;
      moves = true;
      const double vmax = arm_.model.max_speed_rad_per_s[i];
      g.cap = std::min(g.cap, m.vel * vmax / d);
      g.accel = std::min(g.accel, m.accel * vmax / kJointRampS / d);
      g.decel = std::min(g.decel, m.decel * vmax / kJointRampS / d);
    }
    if (moves) pieces_.push_back(g);
  }
  static double Interp(const std::array<double, kArcSamples + 1>& arc,
                       double tau) {
    const double x = std::clamp(tau, 0.0, 1.0) * kArcSamples;
    const int i = std::min(static_cast<int>(x), kArcSamples - 1);
    return arc[i] + (x - i) * (arc[i + 1] - arc[i]);
  }
  static double InverseArc(const std::array<double, kArcSamples + 1>& arc,
                           double a) {
    const auto it = std::upper_bound(arc.begin(), arc.end(), a);
    if (it == arc.begin()) return 0.0;
    if (it == arc.end()) return 1.0;
    const int i = static_cast<int>(it - arc.begin()) - 1;
    const double span = arc[i + 1] - arc[i];
    const double f = span > 0 ? (a - arc[i]) / span : 0.0;
    return (i + f) / kArcSamples;
  }
  void Rest(std::size_t j, ArmState* s) const {
    s->at_rest = true;
    s->joint = true;
    s->q = arm_.moves[j].q;
    s->move = static_cast<std::uint32_t>(j);
    s->fraction = 1.0;
  }

  const ArmProgram& arm_;
  const char* who_;
  std::vector<Eigen::Vector3d> p_;
  std::vector<Eigen::Quaterniond> r_;
  std::vector<double> L_;
  std::vector<Piece> pieces_;
  std::vector<Blend> blends_;
  std::vector<Run> runs_;
  std::size_t hint_ = 0;
  kinematics::IkSolutions ik_;
};

// The master's events: its target passes and arrivals, its departures after
// a hold.
struct Event {
  double t = 0.0;
  WaypointKind kind = WaypointKind::kTarget;
  std::uint32_t move = 0;
};

}  // namespace

Eigen::Vector3d BlendPoint(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                           const Eigen::Vector3d& p2, double tau) {
  const double s = 1.0 - tau;
  return s * s * p0 + 2.0 * s * tau * p1 + tau * tau * p2;
}

ExecutedPrograms ExecutePrograms(const ArmProgram& master,
                                 const ArmProgram& slave,
                                 const ExecutionLimits& limits) {
  if (master.moves.size() != slave.moves.size() || master.moves.size() < 2)
    throw InvalidArgument(
        "programs", "the two programs must have as many moves, at least 2 (" +
                        std::to_string(master.moves.size()) + " and " +
                        std::to_string(slave.moves.size()) + ")");
  if (master.sync_after != slave.sync_after)
    throw InvalidArgument("programs",
                          "the two programs must hand-shake at the same "
                          "targets");
  if (!(limits.cycle_s > 0 && limits.cycle_s <= 1) ||
      !(limits.accel_mm_per_s2 > 0) || !std::isfinite(limits.accel_mm_per_s2))
    throw InvalidArgument("limits", "cycle in (0, 1] s, acceleration > 0");
  ArmTimeline arm[2] = {ArmTimeline(master, limits, "master"),
                        ArmTimeline(slave, limits, "slave")};
  ExecutedPrograms out;
  // The co-run: each arm's runs one after the other; at a handshake both
  // go on when the later one arrives.
  std::size_t next_run[2] = {0, 0};
  double clock[2] = {0.0, 0.0};
  std::vector<std::pair<double, double>> master_holds;  // [arrive, leave)
  std::vector<std::size_t> syncs = master.sync_after;
  syncs.push_back(master.moves.size() - 1);  // the end: both done
  for (const std::size_t s : syncs) {
    if (s == 0) continue;
    for (int a = 0; a < 2; ++a) {
      std::vector<Run>& runs = arm[a].runs();
      while (next_run[a] < runs.size() && runs[next_run[a]].end <= s) {
        Run& r = runs[next_run[a]++];
        r.t_start = clock[a];
        clock[a] += r.duration;
      }
    }
    const double t = std::max(clock[0], clock[1]);
    for (int a = 0; a < 2; ++a) {
      if (clock[a] < t - kSameTimeS) {
        ++out.holds;
        out.max_hold_s = std::max(out.max_hold_s, t - clock[a]);
        if (a == 0) master_holds.emplace_back(clock[0], t);
      }
      clock[a] = t;
    }
  }
  const double t_end = clock[0];
  out.duration_s = t_end;
  if (!(t_end / limits.cycle_s <= limits.max_cycles))
    throw InvalidArgument(
        "programs", "the programs would run " + FormatNumber(t_end) +
                        " s, more than " + FormatNumber(limits.max_cycles) +
                        " cycles of " + FormatNumber(limits.cycle_s * 1000) +
                        " ms (their speeds are too low)");
  // The master's events in order.
  std::vector<Event> events;
  events.push_back({0.0, WaypointKind::kTarget, 0});
  out.target_time_s.assign(master.moves.size(), 0.0);
  std::size_t hold = 0;
  std::size_t last_end = 0;
  for (const Run& r : arm[0].runs()) {
    for (std::size_t p = last_end + 1; p < r.end; ++p) {
      const double t = r.t_start + arm[0].PassTime(r, p);
      out.target_time_s[p] = t;
      events.push_back(
          {t, WaypointKind::kTarget, static_cast<std::uint32_t>(p)});
    }
    last_end = r.end;
    const double arrive = r.t_start + r.duration;
    out.target_time_s[r.end] = arrive;
    events.push_back(
        {arrive, WaypointKind::kTarget, static_cast<std::uint32_t>(r.end)});
    while (hold < master_holds.size() &&
           master_holds[hold].first < arrive - kSameTimeS)
      ++hold;
    if (hold < master_holds.size() &&
        std::abs(master_holds[hold].first - arrive) <= kSameTimeS) {
      const double leave = master_holds[hold].second;
      if (leave > arrive + kSameTimeS && r.end + 1 < master.moves.size())
        events.push_back({leave, WaypointKind::kDeparture,
                          static_cast<std::uint32_t>(r.end)});
      ++hold;
    }
  }
  // Merged with the cycle's instants; a hold with no instant inside gets
  // one halfway (its gate is low however short it is).
  // Each instant's joints, both arms, as the instants come.
  const long cycles = static_cast<long>(std::ceil(t_end / limits.cycle_s));
  out.waypoints.reserve(static_cast<std::size_t>(cycles) + events.size() +
                        out.holds + 2);
  Joints prev[2] = {master.moves[0].q, slave.moves[0].q};
  long prev_piece[2] = {-1, -1};
  const auto emit = [&](double t, const Event& ev) {
    ExecutedWaypoint w;
    w.t_s = t;
    w.kind = ev.kind;
    for (int a = 0; a < 2; ++a) {
      const ArmState s = arm[a].At(t);
      const Joints q = arm[a].JointsOf(s, prev[a], t);
      if (s.piece >= 0 && s.piece == prev_piece[a]) {
        // The line between the two setpoints, as the servo runs it.
        out.max_line_off_mm =
            std::max({out.max_line_off_mm, arm[a].LineOff(q, s.move),
                      arm[a].LineOff(0.5 * (q + prev[a]), s.move)});
      }
      prev_piece[a] = s.piece;
      prev[a] = q;
      (a == 0 ? w.q_master : w.q_slave) = q;
      if (a == 0) {
        w.move = s.move;
        w.fraction = s.fraction;
      }
    }
    if (ev.kind != WaypointKind::kMoving) {
      w.move = ev.move;
      w.fraction = 1.0;
    }
    out.waypoints.push_back(w);
  };
  const auto after_last = [&](double t) {
    return out.waypoints.empty() || t > out.waypoints.back().t_s + kSameTimeS;
  };
  // The cycle's instants merged with the master's events; a hold with no
  // instant inside gets one halfway (its gate is low however short it is).
  const auto cycle_event = [&](double t) {
    const ArmState s = arm[0].At(t);
    return Event{t, s.at_rest ? WaypointKind::kHold : WaypointKind::kMoving,
                 s.move};
  };
  std::size_t e = 0;
  for (long k = 0; k <= cycles; ++k) {
    const double t = static_cast<double>(k) * limits.cycle_s;
    while (e < events.size() && events[e].t <= t + kSameTimeS) {
      if (events[e].kind == WaypointKind::kDeparture &&
          !out.waypoints.empty() &&
          out.waypoints.back().kind == WaypointKind::kTarget) {
        const double mid = 0.5 * (out.waypoints.back().t_s + events[e].t);
        emit(mid, {mid, WaypointKind::kHold, events[e].move});
      }
      if (after_last(events[e].t)) emit(events[e].t, events[e]);
      ++e;
    }
    if (t >= t_end - kSameTimeS) break;
    if (after_last(t)) emit(t, cycle_event(t));
  }
  for (; e < events.size(); ++e)
    if (after_last(events[e].t)) emit(events[e].t, events[e]);
  if (out.waypoints.back().t_s < t_end - kSameTimeS)
    emit(t_end, cycle_event(t_end));
  return out;
}

// --- ExecutedPointSource
// ------------------------------------------------------

ExecutedPointSource::ExecutedPointSource(
    std::shared_ptr<const ExecutedPrograms> programs,
    std::shared_ptr<PointSource> targets)
    : programs_(std::move(programs)), targets_(std::move(targets)) {
  if (!programs_ || !targets_)
    throw InvalidArgument("programs", "executed programs need their targets");
  for (const ExecutedWaypoint& w : programs_->waypoints)
    if (w.move >= targets_->size())
      throw InvalidArgument("programs", "a waypoint's move is beyond the plan");
}

const PlannedPoint& ExecutedPointSource::Target(std::size_t j) {
  const std::size_t lo = j > 0 ? j - 1 : 0;
  const std::size_t hi = std::min(j + 1, targets_->size() - 1);
  if (lo < batch_first_ || hi >= batch_first_ + batch_.size()) {
    batch_first_ = lo;
    batch_.resize(std::min(kPointReadBatch, targets_->size() - lo));
    targets_->Read(batch_first_, batch_);
  }
  return batch_[j - batch_first_];
}

void ExecutedPointSource::Read(std::size_t first, std::span<PlannedPoint> out) {
  const auto& w = programs_->waypoints;
  if (first > w.size() || out.size() > w.size() - first)
    throw std::out_of_range("ExecutedPointSource::Read past the end");
  for (std::size_t i = 0; i < out.size(); ++i) {
    const ExecutedWaypoint& x = w[first + i];
    PlannedPoint& p = out[i];
    const std::size_t j = x.move;
    const PlannedPoint here = Target(j);
    const auto same_line = [&](const PlannedPoint& o) {
      return o.acquire && here.acquire && o.line == here.line && here.line >= 0;
    };
    p = here;
    p.q_master = x.q_master;
    p.q_slave = x.q_slave;
    p.plan_point = false;
    switch (x.kind) {
      case WaypointKind::kTarget: {
        bool on = false;
        if (j > 0) on = same_line(Target(j - 1));
        if (!on && j + 1 < targets_->size()) on = same_line(Target(j + 1));
        p.plan_point = on;
        break;
      }
      case WaypointKind::kDeparture:
        break;
      case WaypointKind::kHold:
        p.acquire = false;
        p.line = -1;
        break;
      case WaypointKind::kMoving: {
        const PlannedPoint before = Target(j - 1);
        const double f = x.fraction;
        p.u_mm = before.u_mm + f * (here.u_mm - before.u_mm);
        p.v_mm = before.v_mm + f * (here.v_mm - before.v_mm);
        p.positioner_rad = before.positioner_rad +
                           f * (here.positioner_rad - before.positioner_rad);
        const bool on = same_line(before);
        p.acquire = on;
        p.line = on ? here.line : -1;
        break;
      }
    }
    // The programs' own points: the records where the board's increments
    // fall (jobs::ProgramMotion::MarkRecords), not at the targets.
    if (programs_->own_points) {
      p.plan_point = x.records > 0;
      p.expected_records = x.records;
    }
  }
}

}  // namespace utcell::hw
