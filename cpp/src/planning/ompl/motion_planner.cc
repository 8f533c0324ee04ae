#include "sati/planning/motion_planner.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/datastructures/NearestNeighborsSqrtApprox.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "free_states.h"
#include "path_mending.h"

namespace sati::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string DescribePairs(const std::vector<NamedPair>& pairs) {
  std::ostringstream ss;
  for (std::size_t i = 0; i < pairs.size() && i < 3; ++i) {
    ss << (i ? ", " : "") << pairs[i].first << " with " << pairs[i].second;
  }
  if (pairs.size() > 3) ss << " and " << pairs.size() - 3 << " more";
  return pairs.empty() ? "unknown bodies" : ss.str();
}

/* RRTConnect with its own generator reseeded per query. */
class SeededRrtConnect : public og::RRTConnect {
 public:
  using og::RRTConnect::RRTConnect;
  void Seed(unsigned seed) { rng_.setLocalSeed(seed); }
};

/* OMPL objects for one group, built once and reused by every query of that group. */
struct GroupContext {
  std::shared_ptr<ob::RealVectorStateSpace> space;
  ob::SpaceInformationPtr si;
  std::shared_ptr<SeededRrtConnect> planner;
  Eigen::VectorXd base;  // full state: the variables outside the group during a query
  double resolution = -1.0;
  bool clearance = false;  // check sampled states with the scene's clearance
  bool certify = true;     // certify motions between the sampled states
  unsigned seed = 1;       // seeds each new sampler
  const CollisionChecker* checker = nullptr;
  const Group* group = nullptr;
  Clock::time_point deadline = Clock::time_point::max();  // motions after it are refused
  mutable std::uint64_t motion_checks = 0;  // motions checked in the current query
  int mended = 0;  // edges of the current query's path that Mend gave a middle state
  // States the current search found free (at its clearance setting): their checks are skipped.
  mutable internal::FreeStates known_free;
  std::uint64_t check_limit = std::numeric_limits<std::uint64_t>::max();  // then refused

  Eigen::VectorXd Values(const ob::State* s) const {
    const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
    return Eigen::Map<const Eigen::VectorXd>(rv->values, group->variables.size());
  }
};

/* OMPL's sampler with its own seed, so a query is repeatable. */
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, unsigned seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

/* The simplifier with its own seed (its shortcuts are random). */
class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, const ob::GoalPtr& goal, unsigned seed)
      : og::PathSimplifier(si, goal) {
    rng_.setLocalSeed(seed);
  }
};

/* Checks a motion at the context's resolution, then certifies it free in between under the
   exact shapes: a path made of accepted motions is free, not only at its sampled states. */
class CertifiedMotionValidator : public ob::MotionValidator {
 public:
  CertifiedMotionValidator(const ob::SpaceInformationPtr& si, const GroupContext* ctx)
      : ob::MotionValidator(si), ctx_(ctx) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    // Past the deadline every motion is refused at once: the search and the simplifier then
    // end within one of their steps (the path they hold stays valid).
    if (Clock::now() >= ctx_->deadline || ctx_->motion_checks >= ctx_->check_limit) return false;
    ++ctx_->motion_checks;
    // s1 is free (OMPL's convention: RRTConnect's tree states, or a state it has just
    // checked; the simplifier's path states). s2 often is too: a goal-tree motion ends at a
    // tree state, a simplifier's motion at a path state.
    const double* end = s2->as<ob::RealVectorStateSpace::StateType>()->values;
    const std::size_t n = ctx_->group->variables.size();
    const KnownFree known =
        ctx_->known_free.Contains(end, n) ? KnownFree::kBoth : KnownFree::kStart;
    const bool collides = MotionInCollision(*ctx_->checker, *ctx_->group, ctx_->base,
                                            ctx_->Values(s1), ctx_->Values(s2), ctx_->resolution,
                                            ctx_->clearance, ctx_->certify, ctx_->deadline,
                                            known);
    if (!collides) ctx_->known_free.Add(end, n);
    (collides ? invalid_ : valid_)++;
    return !collides;
  }

  /* RRTConnect and the simplifier only use the form above; this one reports s1 as the last
     valid state of a colliding motion (conservative). */
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    if (checkMotion(s1, s2)) return true;
    if (last_valid.first != nullptr) si_->copyState(last_valid.first, s1);
    last_valid.second = 0.0;
    return false;
  }

 private:
  const GroupContext* ctx_;
};

/* True when every edge of path is certified free. The edges' sampled states passed when the
   search or the simplifier made them, so only the certification is run. certified: the edges
   certified before the first that was not (all of them when true). */
bool Certified(const GroupContext& ctx, const og::PathGeometric& path, std::size_t* certified) {
  *certified = 0;
  for (std::size_t k = 1; k < path.getStateCount(); ++k) {
    if (Clock::now() >= ctx.deadline ||
        MotionCollidesBetween(*ctx.checker, *ctx.group, ctx.base, ctx.Values(path.getState(k - 1)),
                              ctx.Values(path.getState(k)), ctx.resolution, ctx.deadline)) {
      return false;
    }
    ++*certified;
  }
  return true;
}

/* Mends path's edges that fail their certification (internal::MendPath), after its first
   certified edges (Certified's count); false when one cannot be mended. */
bool Mend(GroupContext& ctx, og::PathGeometric& path, std::size_t certified) {
  std::vector<Eigen::VectorXd> states;
  for (std::size_t k = 0; k < path.getStateCount(); ++k) {
    states.push_back(ctx.Values(path.getState(k)));
  }
  internal::MendParams params;
  params.resolution = ctx.resolution;
  params.clearance = ctx.clearance;
  params.seed = ctx.seed;
  params.deadline = ctx.deadline;
  const ob::RealVectorBounds& bounds = ctx.space->getBounds();
  params.lower = Eigen::Map<const Eigen::VectorXd>(bounds.low.data(), bounds.low.size());
  params.upper = Eigen::Map<const Eigen::VectorXd>(bounds.high.data(), bounds.high.size());
  const auto mended =
      internal::MendPath(*ctx.checker, *ctx.group, ctx.base, states, certified, params,
                         &ctx.mended);
  if (!mended) return false;
  path.clear();
  ob::ScopedState<> s(ctx.space);
  for (const auto& v : *mended) {
    for (int i = 0; i < v.size(); ++i) s[i] = v[i];
    path.append(s.get());
  }
  return true;
}

/* Shortcuts and drops vertices of path with lazy motion checks (at the sampled states only:
   the caller certifies the result). Its work is bounded by a budget of motion checks, not
   time, so that a seed repeats the path; no step starts after the deadline. */
void Simplify(GroupContext& ctx, const ob::GoalPtr& goal, const PlannerParams& params,
              Clock::time_point deadline, og::PathGeometric& path) {
  ctx.certify = false;
  ctx.check_limit = ctx.motion_checks +
                    std::max<std::uint64_t>(50, static_cast<std::uint64_t>(
                        params.simplify_effort * static_cast<double>(ctx.motion_checks)));
  SeededSimplifier simplifier(ctx.si, goal, ctx.seed);
  const std::size_t states = path.getStateCount();
  if (Clock::now() < deadline) simplifier.reduceVertices(path, states);
  for (int round = 0; round < 4 && Clock::now() < deadline; ++round) {
    if (!simplifier.shortcutPath(path, 25, 10)) break;
  }
  if (Clock::now() < deadline) simplifier.reduceVertices(path, states);
}

}  // namespace

struct MotionPlanner::Impl {
  std::shared_ptr<const RobotModel> model;
  const CollisionChecker* checker;
  IkSolver* ik;
  std::map<const Group*, std::unique_ptr<GroupContext>> contexts;

  GroupContext& Context(const Group& group, const PlannerParams& params);
  Status CollectGoals(const PlanRequest& req, const PlannerParams& params, Clock::time_point t0,
                      int first_round, std::vector<Eigen::VectorXd>& goals);
  Status CheckJointGoal(const Eigen::VectorXd& start_full, const Group& group,
                        const Eigen::VectorXd& goal, std::vector<Eigen::VectorXd>& goals);
  bool TryDirect(const Eigen::VectorXd& start_full, const Group& group, std::size_t first,
                 std::vector<Eigen::VectorXd>& goals, double resolution, bool clearance,
                 Clock::time_point deadline, std::vector<Eigen::VectorXd>& path);
  /* RRTConnect from start to one of goals, within the deadline and max_checks motion checks. */
  Status Search(GroupContext& ctx, const Eigen::VectorXd& start,
                const std::vector<Eigen::VectorXd>& goals, const PlannerParams& params,
                Clock::time_point deadline, std::uint64_t max_checks,
                std::vector<Eigen::VectorXd>& path);
  bool KeepsClearance(const Eigen::VectorXd& start_full, const Group& group,
                      const std::vector<Eigen::VectorXd>& goals) const;
};

MotionPlanner::MotionPlanner(std::shared_ptr<const RobotModel> model,
                             const CollisionChecker* checker, IkSolver* ik)
    : impl_(std::make_unique<Impl>()) {
  impl_->model = std::move(model);
  impl_->checker = checker;
  impl_->ik = ik;
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
}

MotionPlanner::~MotionPlanner() = default;

GroupContext& MotionPlanner::Impl::Context(const Group& group, const PlannerParams& params) {
  auto& slot = contexts[&group];
  if (!slot) {
    slot = std::make_unique<GroupContext>();
    const int n = static_cast<int>(group.variables.size());
    slot->space = std::make_shared<ob::RealVectorStateSpace>(n);
    ob::RealVectorBounds bounds(n);
    for (int i = 0; i < n; ++i) {
      bounds.setLow(i, model->variables()[group.variables[i]].lower);
      bounds.setHigh(i, model->variables()[group.variables[i]].upper);
    }
    slot->space->setBounds(bounds);
    slot->si = std::make_shared<ob::SpaceInformation>(slot->space);
    GroupContext* ctx = slot.get();
    ctx->checker = checker;
    ctx->group = &group;
    const CollisionChecker* cc = checker;
    const Group* g = &group;
    // Scratch state for the checker; the planner is single-threaded.
    auto scratch = std::make_shared<Eigen::VectorXd>();
    slot->si->setStateValidityChecker([ctx, cc, g, scratch, n](const ob::State* s) {
      const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
      *scratch = ctx->base;
      for (int i = 0; i < n; ++i) (*scratch)[g->variables[i]] = rv->values[i];
      const bool free = !cc->InCollision(*scratch, g, ctx->clearance);
      if (free) ctx->known_free.Add(rv->values, n);
      return free;
    });
    slot->space->setStateSamplerAllocator([ctx](const ob::StateSpace* space) {
      return std::make_shared<SeededSampler>(space, ctx->seed);
    });
    slot->si->setMotionValidator(std::make_shared<CertifiedMotionValidator>(slot->si, ctx));
    slot->si->setup();
    slot->planner = std::make_shared<SeededRrtConnect>(slot->si);
    // GNAT, OMPL's default, picks its pivots with a generator no seed reaches (GreedyKCenters);
    // the square-root approximation is deterministic, so a seed repeats a plan.
    slot->planner->setNearestNeighbors<ompl::NearestNeighborsSqrtApprox>();
  }
  slot->resolution = params.motion_resolution;
  slot->seed = params.seed;
  if (params.range > 0) slot->planner->setRange(params.range);
  return *slot;
}

Status MotionPlanner::Impl::CollectGoals(const PlanRequest& req, const PlannerParams& params,
                                         Clock::time_point t0, int first_round,
                                         std::vector<Eigen::VectorXd>& goals) {
  const Group& group = *req.group;
  const PoseGoal& goal = *req.pose_goal;
  std::vector<double> yaws = goal.yaw_offsets.empty() ? std::vector<double>{0.0} : goal.yaw_offsets;
  const double budget = params.timeout * params.ik_time_fraction;
  Status last = {StatusCode::kUnreachable, "no IK solution"};
  IkParams ik_params = params.ik;
  for (int round = first_round; round < params.goal_candidates; ++round) {
    for (double yaw : yaws) {
      if (static_cast<int>(goals.size()) >= params.goal_candidates) return Status::Ok();
      const double left = budget - Since(t0);
      if (left <= 0 && !goals.empty()) return Status::Ok();
      // The first candidate may take the whole IK time limit; further ones are a bonus.
      const double limit = goals.empty() ? params.ik.timeout : params.extra_candidate_timeout;
      ik_params.timeout = std::max(1e-3, std::min(limit, left));
      ik_params.random_start = round > 0;
      const Eigen::Isometry3d target = goal.pose * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
      IkResult r = ik->Solve(req.start, group, goal.link, target, ik_params, checker);
      if (!r.status.ok()) {
        if (last.code != StatusCode::kGoalInCollision) last = r.status;
        if (r.status.code == StatusCode::kUnreachable && r.attempts == 0) return last;  // too far
        continue;
      }
      const Eigen::VectorXd v = GroupValues(r.state, group);
      bool distinct = true;
      for (const auto& g : goals) distinct = distinct && (g - v).norm() > 0.1;
      if (distinct) goals.push_back(v);
    }
    if (Since(t0) > budget && !goals.empty()) break;
  }
  return goals.empty() ? last : Status::Ok();
}

Status MotionPlanner::Impl::Search(GroupContext& ctx, const Eigen::VectorXd& start,
                                   const std::vector<Eigen::VectorXd>& goals,
                                   const PlannerParams& params, Clock::time_point deadline,
                                   std::uint64_t max_checks, std::vector<Eigen::VectorXd>& path) {
  const int n = static_cast<int>(start.size());
  auto to_state = [&](const Eigen::VectorXd& v, ob::State* s) {
    for (int i = 0; i < n; ++i) s->as<ob::RealVectorStateSpace::StateType>()->values[i] = v[i];
  };
  auto pdef = std::make_shared<ob::ProblemDefinition>(ctx.si);
  ob::ScopedState<> s(ctx.space);
  to_state(start, s.get());
  pdef->addStartState(s);
  auto goal_states = std::make_shared<ob::GoalStates>(ctx.si);
  for (const auto& g : goals) {
    ob::ScopedState<> gs(ctx.space);
    to_state(g, gs.get());
    goal_states->addState(gs);
  }
  pdef->setGoal(goal_states);
  ctx.deadline = deadline;
  // Lazy first: the search checks sampled states only, and so does the simplifier; the
  // simplified path is then certified edge by edge, and if that fails the search's own path.
  // If both fail (an edge slipped past an obstacle between states motion_resolution apart),
  // the simplified path's failing edges are mended; only if that fails too does the search run
  // again with every motion certified. max_checks counts the motions of all of it.
  ob::PlannerStatus st;
  ctx.motion_checks = 0;
  ctx.mended = 0;
  ctx.known_free.Clear();  // the last search's states were checked at another setting
  og::PathGeometric* geometric = nullptr;
  for (bool certify : {false, true}) {
    ctx.certify = certify;
    ctx.check_limit = max_checks;
    ctx.planner->clear();  // also drops the sampler: the next one starts from ctx.seed
    ctx.planner->Seed(ctx.seed);
    pdef->clearSolutionPaths();
    ctx.planner->setProblemDefinition(pdef);
    const GroupContext* c = &ctx;
    const auto ptc = ob::PlannerTerminationCondition([c, max_checks, deadline] {
      return c->motion_checks >= max_checks || Clock::now() >= deadline;
    });
    st = ctx.planner->solve(ptc);
    if (st != ob::PlannerStatus::EXACT_SOLUTION) break;
    geometric = pdef->getSolutionPath()->as<og::PathGeometric>();
    std::optional<og::PathGeometric> simplified;
    std::size_t simplified_certified = 0, found_certified = 0;
    if (params.simplify) {
      const og::PathGeometric found(*geometric);
      Simplify(ctx, goal_states, params, deadline, *geometric);
      if (Certified(ctx, *geometric, &simplified_certified)) break;
      simplified = *geometric;
      *geometric = found;
    }
    // A certifying search checked every motion of its path in full.
    if (certify || Certified(ctx, *geometric, &found_certified)) break;
    // A middle state on each edge that slips past an obstacle mends most paths, for far less
    // than the certifying search.
    og::PathGeometric& mended = simplified ? *simplified : *geometric;
    if (Mend(ctx, mended, simplified ? simplified_certified : found_certified)) {
      // The middle states add corners: drop the vertices a certified motion can skip, with
      // a few checks (a seed repeats it).
      ctx.certify = true;
      ctx.check_limit = ctx.motion_checks + 2 * mended.getStateCount();
      SeededSimplifier(ctx.si, goal_states, ctx.seed)
          .reduceVertices(mended, mended.getStateCount());
      ctx.check_limit = std::numeric_limits<std::uint64_t>::max();
      *geometric = mended;
      break;
    }
    st = ob::PlannerStatus::TIMEOUT;
  }
  ctx.certify = true;
  if (st != ob::PlannerStatus::EXACT_SOLUTION) {
    std::ostringstream ss;
    ss << "RRTConnect found no path within " << static_cast<int>(params.timeout * 1000) << " ms ("
       << st.asString() << ")";
    return {StatusCode::kTimeout, ss.str()};
  }
  for (std::size_t k = 0; k < geometric->getStateCount(); ++k) {
    const auto* rv = geometric->getState(k)->as<ob::RealVectorStateSpace::StateType>();
    path.emplace_back(Eigen::Map<const Eigen::VectorXd>(rv->values, n));
  }
  return Status::Ok();
}

Status MotionPlanner::Impl::CheckJointGoal(const Eigen::VectorXd& start_full, const Group& group,
                                           const Eigen::VectorXd& goal,
                                           std::vector<Eigen::VectorXd>& goals) {
  if (goal.size() != static_cast<int>(group.variables.size()) ||
      !model->WithinLimits(WithGroup(start_full, group, goal), 1e-6)) {
    return {StatusCode::kInvalidArgument,
            "the joint goal has the wrong size or is outside the joint limits"};
  }
  const Eigen::VectorXd goal_full = WithGroup(start_full, group, goal);
  if (checker->InCollision(goal_full, &group)) {
    return {StatusCode::kGoalInCollision,
            "the goal state is in collision: " + DescribePairs(checker->CollidingPairs(goal_full))};
  }
  goals.push_back(goal);
  return Status::Ok();
}

bool MotionPlanner::Impl::KeepsClearance(const Eigen::VectorXd& start_full, const Group& group,
                                         const std::vector<Eigen::VectorXd>& goals) const {
  if (!checker->HasClearance() || checker->InCollision(start_full, &group, true)) return false;
  for (const auto& g : goals) {
    if (checker->InCollision(WithGroup(start_full, group, g), &group, true)) return false;
  }
  return true;
}

bool MotionPlanner::Impl::TryDirect(const Eigen::VectorXd& start_full, const Group& group,
                                    std::size_t first, std::vector<Eigen::VectorXd>& goals,
                                    double resolution, bool clearance,
                                    Clock::time_point deadline,
                                    std::vector<Eigen::VectorXd>& path) {
  const Eigen::VectorXd start = GroupValues(start_full, group);
  std::sort(goals.begin() + first, goals.end(),
            [&](const auto& a, const auto& b) { return (a - start).norm() < (b - start).norm(); });
  for (std::size_t k = first; k < goals.size(); ++k) {
    if (!MotionInCollision(*checker, group, start_full, start, goals[k], resolution, clearance,
                           true, deadline)) {
      path = {start, goals[k]};
      return true;
    }
  }
  return false;
}

PlanResult MotionPlanner::Plan(const PlanRequest& req, const PlannerParams& params) {
  const auto t0 = Clock::now();
  PlanResult result;
  auto fail = [&](StatusCode code, const std::string& message) {
    result.status = {code, message};
    result.planning_time = Since(t0);
    return result;
  };
  const RobotModel& model = *impl_->model;
  if (req.group == nullptr) return fail(StatusCode::kInvalidArgument, "no group given");
  const Group& group = *req.group;
  if (req.start.size() != model.num_variables() || !model.WithinLimits(req.start, 1e-3)) {
    return fail(StatusCode::kInvalidArgument, "the start state is outside the joint limits");
  }
  const Eigen::VectorXd start_full = model.Clamp(req.start);
  impl_->ik->Seed(params.seed);
  if (impl_->checker->InCollision(start_full, &group)) {
    return fail(StatusCode::kStartInCollision,
                "the start state is in collision: " +
                    DescribePairs(impl_->checker->CollidingPairs(start_full)));
  }
  std::vector<Eigen::VectorXd> goals;
  PlanRequest clamped = req;
  clamped.start = start_full;
  // With try_direct, a pose goal first gets one IK solution: if the straight motion to it is
  // free (the common tabletop case) the other candidates are never computed.
  PlannerParams first = params;
  if (params.try_direct) first.goal_candidates = 1;
  const Status s = req.joint_goal ? impl_->CheckJointGoal(start_full, group, *req.joint_goal, goals)
                   : req.pose_goal ? impl_->CollectGoals(clamped, first, t0, 0, goals)
                                   : Status{StatusCode::kInvalidArgument,
                                            "the request has neither a joint nor a pose goal"};
  if (!s.ok()) return fail(s.code, s.message);
  const Eigen::VectorXd start = GroupValues(start_full, group);
  std::vector<Eigen::VectorXd> path;
  const bool clearance = params.use_clearance && impl_->KeepsClearance(start_full, group, goals);
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(params.timeout));
  if (params.try_direct) {
    impl_->TryDirect(start_full, group, 0, goals, params.motion_resolution, clearance, deadline, path);
    const std::size_t tried = goals.size();
    if (path.empty() && req.pose_goal && params.goal_candidates > 1) {
      impl_->CollectGoals(clamped, params, t0, 1, goals);  // at least one goal exists already
      impl_->TryDirect(start_full, group, tried, goals, params.motion_resolution, clearance, deadline, path);
    }
    if (!path.empty()) result.method = "direct";
    result.clearance_applied = clearance && !path.empty();
  }
  result.goal_candidates = static_cast<int>(goals.size());
  if (path.empty()) {
    GroupContext& ctx = impl_->Context(group, params);
    ctx.base = start_full;
    if (Clock::now() >= deadline) {
      return fail(StatusCode::kTimeout, "no time left after collecting IK goals");
    }
    Status searched = {StatusCode::kTimeout, ""};
    if (clearance) {  // a few checks with clearance, then the exact shapes only
      ctx.clearance = true;
      searched = impl_->Search(ctx, start, goals, params,
                               Clock::now() + (deadline - Clock::now()) / 2,
                               params.clearance_checks, path);
      result.clearance_applied = searched.ok();
      ctx.clearance = false;
      if (!searched.ok() && params.try_direct &&
          impl_->TryDirect(start_full, group, 0, goals, params.motion_resolution, false, deadline, path)) {
        searched = Status::Ok();
        result.method = "direct";
      }
    }
    if (!searched.ok()) {
      searched = impl_->Search(ctx, start, goals, params, deadline,
                               std::numeric_limits<std::uint64_t>::max(), path);
    }
    if (!searched.ok()) return fail(searched.code, searched.message);
    if (result.method.empty()) {
      result.method = "rrtconnect";
      result.mended_edges = ctx.mended;
    }
  }
  result.path = path;
  result.path_length = PathLength(path);
  result.goal_state = WithGroup(start_full, group, path.back());
  // Blended corners leave the certified path: each blend's chords get the same motion check
  // (with the clearance the path kept), and one that fails is shrunk, at worst to a stop.
  const CollisionChecker& checker = *impl_->checker;
  const bool keep = result.clearance_applied;
  const MotionCheck blend_free =
      BlendMotionCheck(checker, group, start_full, params.motion_resolution, keep, deadline);
  result.trajectory = TimeParametrize(path, VelocityLimits(model, group), params.time, blend_free);
  result.trajectory.variables = group.variables;
  result.planning_time = Since(t0);
  return result;
}

}  // namespace sati::planning
