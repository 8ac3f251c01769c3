// Cooperative transportation with dynamic role assignment
// (Chaimowicz, Campos, Kumar: "Dynamic Role Assignment for Cooperative Robots").
//
// N robots search a square arena [0, W] x [0, W] for M objects and carry them to a goal
// square [0, goal_size] x [0, goal_size] in its lower-left corner.  Object j needs k[j]
// robots and is worth v[j].  Each robot is an automaton whose modes are the paper's five
// roles (Figure 2); edge kinds follow the figure: `kind allocation` for its solid arrows,
// `kind reallocation` for its dashed ones.
//
// Every choice the paper leaves open is a param or marked "Choice:" (docs/experiments.md
// lists them).  Motion is straight lines at constant speed, so every guard on time and
// position has a closed-form crossing time in the simulator (hyauto simulate --explain).
// Paper: 20 robots, 30 objects.
param N = 20
param M = 30
// Reallocation threshold: a robot in role r takes an offered role r' when mu_r' - mu_r > tau.
param tau = 1.0
// Choice: arena side, robot speed, sensing radius, contact distance and goal size are
// not given in the paper.
param W = 100.0
param speed = 1.0
param sense = 6.0
param reach = 1.0
param goal_size = 10.0
// Choice: a leader re-broadcasts its offer every offer_period time units; an explorer
// walks straight for turn_period time units (or to a wall), then turns at random.
param offer_period = 5.0
param turn_period = 25.0
// Choice: the distance unit of the utility's f(d) = 1 + d / dist_unit (see fun mu).
param dist_unit = 1.0

// Objects, {k, v} drawn as in the paper: k in {2..5}, v in {1..5}.
shared int k[M] in 2..5 = randint(2, 5)
shared int v[M] in 1..5 = randint(1, 5)
// Choice: objects are placed uniformly in the arena outside the goal square.
shared real ox[M] = uniform(goal_size, W)
shared real oy[M] = uniform(goal_size, W)
// The robot leading each object (-1: none), the robots committed to it (its leader,
// approachers and attachers) and the robots attached to it (the leader counts as attached).
shared int leader[M] in -1..N - 1 = -1
shared int committed[M] in 0..N = 0
shared int attached[M] in 0..N = 0
shared bool delivered[M] = false

// A leader offers the roles of its object on offer[j]; an approacher that leaves its
// object to lead another resigns on resign[j].
broadcast channel offer[M]
channel resign[M]

fun dist(ax, ay, bx, by) = hypot(ax - bx, ay - by)
// The utility of a role on object j for a robot at (px, py), in the paper's form
// v^2 / (k_w + 1) + 1 / f(d).  Choice: f(d) = 1 + d / dist_unit, and k_w = k[j] - attached[j],
// the robots the transport still waits for.  Explore has utility 0 and Transport inf
// (never reallocated): those roles take no offers below.
fun mu(j, px, py) = v[j] ^ 2 / (k[j] - attached[j] + 1) + 1 / (1 + dist(px, py, ox[j], oy[j]) / dist_unit)
// Choice: the sensor is a disc of radius sense around the robot.
fun senses(j, px, py) = (px - ox[j]) ^ 2 + (py - oy[j]) ^ 2 <= sense ^ 2
// Choice: approachers drive straight to the object and stop at the contact distance.
fun leg(j, px, py) = max(dist(px, py, ox[j], oy[j]) - reach, 0) / speed
fun towards(j, px, py) = atan2(oy[j] - py, ox[j] - px)
// Choice: each carrier drives straight from where it is to the centre of the goal square
// (the object between them); the object is put there when the first carrier arrives.
fun goal_trip(px, py) = dist(px, py, goal_size / 2, goal_size / 2) / speed
fun goal_heading(px, py) = atan2(goal_size / 2 - py, goal_size / 2 - px)

automaton Robot(id in 0..N - 1) {
    // Choice: robots start anywhere in the arena, heading anywhere.
    continuous x in [0, W] = uniform(0, W)
    continuous y in [0, W] = uniform(0, W)
    discrete real heading = uniform(0, 2 * pi)
    // The timer of the role: the leg of a walk, the offer period, an approach, a trip.
    clock c = 0
    discrete real trip = 0
    // The object of the current role (-1: none).
    discrete int target in -1..M - 1 = -1
    // A leader that leaves its object for a better role remembers the object and where it
    // was, to head back towards it after the new role.
    discrete int mem in -1..M - 1 = -1
    discrete real mem_x = 0
    discrete real mem_y = 0

    initial mode Explore {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= turn_period and x >= 0 and x <= W and y >= 0 and y <= W
    }

    // The leader waits by its object and broadcasts offers until enough robots are
    // committed.  (No invariant: `c <= offer_period or committed[target] >= k[target]`
    // would refuse, by the invariant rule, every move that gives a place back while the
    // leader waits with c > offer_period; the offer edge fires as soon as it can.)
    mode AttachLead {}

    mode Approach {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= trip
    }

    mode Attach {}

    mode Transport {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= trip
    }

    // Choice: the random walk of Explore is straight legs, reflected at the walls.
    edge wander: Explore -> Explore
        when c >= turn_period
        do heading := uniform(0, 2 * pi), c := 0

    edge wall_x: Explore -> Explore
        when x <= 0 and cos(heading) < 0 or x >= W and cos(heading) > 0
        do heading := pi - heading

    edge wall_y: Explore -> Explore
        when y <= 0 and sin(heading) < 0 or y >= W and sin(heading) > 0
        do heading := -heading

    // Allocation: an explorer senses an object nobody leads and becomes its leader; it
    // offers at once (its clock starts at offer_period).
    edge lead: Explore -> AttachLead
        select j in 0..M - 1
        when leader[j] == -1 and not delivered[j] and senses(j, x, y)
        do target := j, leader[j] := id, committed[j] := committed[j] + 1, attached[j] := attached[j] + 1, c := offer_period
        kind allocation

    // Allocation: an explorer that senses an object whose leader still needs robots
    // joins it (no utility involved: the role is found, not offered).
    edge join: Explore -> Approach
        select j in 0..M - 1
        when leader[j] >= 0 and committed[j] < k[j] and senses(j, x, y)
        do target := j, committed[j] := committed[j] + 1, heading := towards(j, x, y), trip := leg(j, x, y), c := 0
        kind allocation

    // Reallocation: an explorer (utility 0) volunteers for an offered role when its
    // utility exceeds tau, and is recruited while the object still needs robots.  The
    // leader's bidding "recruit the volunteers of highest utility" is the broadcast's
    // receiver order: highest priority first, each guard seeing the previous updates.
    edge volunteer: Explore -> Approach
        select j in 0..M - 1
        when committed[j] < k[j] and mu(j, x, y) > tau
        on offer[j]?
        do target := j, committed[j] := committed[j] + 1, heading := towards(j, x, y), trip := leg(j, x, y), c := 0
        priority mu(j, x, y)
        kind reallocation

    edge offer: AttachLead -> AttachLead
        when c >= offer_period and committed[target] < k[target]
        on offer[target]!
        do c := 0

    // A resignation makes the leader offer again at once.
    edge resigned: AttachLead -> AttachLead
        on resign[target]?
        do c := offer_period

    // Reallocation: a leader with no other committed robot leaves its object for a
    // better offer, and remembers it.  Choice: "no attachers" is read as no robot
    // committed besides the leader, so no approacher is left heading for a leaderless
    // object; the object is free again for any explorer that senses it.
    edge abandon: AttachLead -> Approach
        select j in 0..M - 1
        when j != target and committed[target] == 1 and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do mem := target, mem_x := ox[target], mem_y := oy[target], leader[target] := -1, committed[target] := 0, attached[target] := 0, target := j, committed[j] := committed[j] + 1, heading := towards(j, x, y), trip := leg(j, x, y), c := 0
        priority mu(j, x, y)
        kind reallocation

    edge lift: AttachLead -> Transport
        when attached[target] >= k[target]
        do c := 0, trip := goal_trip(x, y), heading := goal_heading(x, y)
        kind allocation

    // Allocation: the approacher reaches the object.
    edge arrive: Approach -> Attach
        when c >= trip
        do attached[target] := attached[target] + 1
        kind allocation

    // Reallocation: an approacher of object i takes a better offer for object j; it
    // resigns from i by giving its place back.  (An edge has one sync, here offer[j]?,
    // so the resignation is the counter update rather than a resign[i]! message.)
    edge switch: Approach -> Approach
        select j in 0..M - 1
        when j != target and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do committed[target] := committed[target] - 1, target := j, committed[j] := committed[j] + 1, heading := towards(j, x, y), trip := leg(j, x, y), c := 0
        priority mu(j, x, y)
        kind reallocation

    // Reallocation: an approacher senses an object nobody leads, worth more than its
    // current role, and becomes its leader; it resigns from its old object.
    edge take_lead: Approach -> AttachLead
        select j in 0..M - 1
        when j != target and leader[j] == -1 and not delivered[j] and senses(j, x, y) and mu(j, x, y) - mu(target, x, y) > tau
        on resign[target]!
        do committed[target] := committed[target] - 1, target := j, leader[j] := id, committed[j] := committed[j] + 1, attached[j] := attached[j] + 1, c := offer_period
        kind reallocation

    // Reallocation: an attacher takes a better offer, detaching and resigning as above.
    edge detach: Attach -> Approach
        select j in 0..M - 1
        when j != target and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do committed[target] := committed[target] - 1, attached[target] := attached[target] - 1, target := j, committed[j] := committed[j] + 1, heading := towards(j, x, y), trip := leg(j, x, y), c := 0
        priority mu(j, x, y)
        kind reallocation

    // Allocation: enough robots are attached; leader and attachers leave together.
    edge carry: Attach -> Transport
        when attached[target] >= k[target]
        do c := 0, trip := goal_trip(x, y), heading := goal_heading(x, y)
        kind allocation

    // Allocation: the object is delivered to the goal.  A robot that remembers an object
    // heads back towards it first (only the first leg of its walk).
    edge deliver: Transport -> Explore
        when c >= trip
        do delivered[target] := true, ox[target] := goal_size / 2, oy[target] := goal_size / 2, target := -1, mem := -1, c := 0, heading := if mem >= 0 then atan2(mem_y - y, mem_x - x) else uniform(0, 2 * pi)
        kind allocation
}

system {
    robots: Robot[N]
    goal: forall j in 0..M - 1: delivered[j]
    // The paper's Figure 6: the percentage of the total value delivered.
    metric value_delivered: 100 * (sum j in 0..M - 1: if delivered[j] then v[j] else 0) / (sum j in 0..M - 1: v[j])
    // With value_delivered: high-value objects go first when it runs ahead of this one.
    metric objects_delivered: 100 * (count j in 0..M - 1: delivered[j]) / M
    metric robots_exploring: count i in 0..N - 1: robots[i].Explore
}
