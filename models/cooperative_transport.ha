// Cooperative transportation with dynamic role assignment
// (Chaimowicz, Campos, Kumar: "Dynamic Role Assignment for Cooperative Robots").
//
// N robots search a square arena [0, W] x [0, W] for M objects and carry them to a goal
// square [0, goal_size] x [0, goal_size] in its lower-left corner.  Object j needs k[j]
// robots and is worth v[j].  Each robot is an automaton whose modes are the paper's five
// roles (Figure 2); edge kinds follow the figure: `kind allocation` for its solid arrows,
// `kind reallocation` for its dashed ones.
//
// Choices the paper leaves open are marked "Choice:".
// Paper: 20 robots, 30 objects.
param N = 20
param M = 30
// Reallocation threshold: a robot in role r takes an offered role r' when mu_r' - mu_r > tau.
param tau = 1.0
// Choice: arena side, robot speed, sensing radius, contact distance and goal size are
// not given in the paper; these are plausible values for its Figure 3 (time unit: the
// time a robot takes to cover one length unit at full speed).
param W = 100.0
param speed = 1.0
param sense = 6.0
param reach = 1.0
param goal_size = 10.0
// Choice: a leader re-broadcasts its offer every offer_period time units; an explorer
// walks straight for turn_period time units, then turns to a new random heading.
param offer_period = 1.0
param turn_period = 8.0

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

// A leader offers the roles of its object on offer[j].  A committed robot that gives its
// role up resigns: it gives its place back in committed[] (and attached[]), and tells the
// leader on resign[j] where its edge has no other sync (see Approach -> Approach).
broadcast channel offer[M]
channel resign[M]

fun dist(ax, ay, bx, by) = hypot(ax - bx, ay - by)
// The utility of a role on object j for a robot at (px, py), in the paper's form
// v^2 / (k_w + 1) + 1 / f(d).  Choice: f(d) = 1 + d, and k_w = k[j] - attached[j], the
// robots the transport still waits for.  Explore has utility 0 and Transport inf
// (never reallocated): those roles take no offers below.
fun mu(j, px, py) = v[j] ^ 2 / (k[j] - attached[j] + 1) + 1 / (1 + dist(px, py, ox[j], oy[j]))
// Choice: the paper's "potential field like controller" is a pull towards the target at
// full speed, slowing down linearly inside the contact distance.
fun pull(px, py, qx, qy) = speed / max(dist(px, py, qx, qy), reach)
fun goal_dist(px, py) = dist(px, py, goal_size / 2, goal_size / 2)
fun goal_heading(px, py) = atan2(goal_size / 2 - py, goal_size / 2 - px)

automaton Robot(id in 0..N - 1) {
    // Choice: robots start anywhere in the arena, heading anywhere.
    continuous x in [0, W] = uniform(0, W)
    continuous y in [0, W] = uniform(0, W)
    continuous heading = uniform(0, 2 * pi)
    clock c = 0
    // The object of the current role (-1: none).
    discrete int target in -1..M - 1 = -1
    // Choice: the duration of the transport, fixed when it starts (the carriers move the
    // object as one rigid body, straight to the centre of the goal square).
    discrete real trip = 0
    // A leader that leaves its object for a better role remembers the object and where it
    // was, to come back to it after the new role.
    discrete int mem in -1..M - 1 = -1
    discrete real mem_x = 0
    discrete real mem_y = 0

    initial mode Explore {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= turn_period and x >= 0 and x <= W and y >= 0 and y <= W
    }

    // The leader waits by its object and broadcasts offers until enough robots are
    // committed.  Choice: while it waits it closes in on the object like an attacher.
    mode AttachLead {
        flow x' = pull(x, y, ox[target], oy[target]) * (ox[target] - x), y' = pull(x, y, ox[target], oy[target]) * (oy[target] - y)
        invariant c <= offer_period or committed[target] >= k[target]
    }

    mode Approach {
        flow x' = pull(x, y, ox[target], oy[target]) * (ox[target] - x), y' = pull(x, y, ox[target], oy[target]) * (oy[target] - y)
    }

    mode Attach {
        flow x' = pull(x, y, ox[target], oy[target]) * (ox[target] - x), y' = pull(x, y, ox[target], oy[target]) * (oy[target] - y)
    }

    mode Transport {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= trip
    }

    // Choice: the random walk of Explore is straight legs of turn_period time units,
    // reflected at the walls.
    edge wander: Explore -> Explore
        when c >= turn_period
        do heading := uniform(0, 2 * pi), c := 0

    edge wall_x: Explore -> Explore
        when x <= 0 and cos(heading) < 0 or x >= W and cos(heading) > 0
        do heading := pi - heading

    edge wall_y: Explore -> Explore
        when y <= 0 and sin(heading) < 0 or y >= W and sin(heading) > 0
        do heading := -heading

    // Allocation: an explorer senses an object nobody leads and becomes its leader.
    // Choice: it offers at once (its clock starts at offer_period).
    edge Explore -> AttachLead
        select j in 0..M - 1
        when leader[j] == -1 and not delivered[j] and dist(x, y, ox[j], oy[j]) <= sense
        do target := j, leader[j] := id, committed[j] := committed[j] + 1, attached[j] := attached[j] + 1, c := offer_period
        kind allocation

    // Reallocation: an explorer (utility 0) volunteers for an offered role when its
    // utility exceeds tau, and is recruited while the object still needs robots.  The
    // leader's bidding "recruit the volunteers of highest utility" is the broadcast's
    // receiver order: highest priority first, each guard seeing the previous updates.
    edge Explore -> Approach
        select j in 0..M - 1
        when committed[j] < k[j] and mu(j, x, y) > tau
        on offer[j]?
        do target := j, committed[j] := committed[j] + 1
        priority mu(j, x, y)
        kind reallocation

    edge offer: AttachLead -> AttachLead
        when c >= offer_period and committed[target] < k[target]
        on offer[target]!
        do c := 0

    // A resignation makes the leader offer again at once.
    edge AttachLead -> AttachLead
        on resign[target]?
        do c := offer_period

    // Reallocation: a leader with no other committed robot leaves its object for a
    // better offer, and remembers it.  Choice: "no attachers" is read as no robot
    // committed besides the leader, so no approacher is left heading for a leaderless
    // object; the object is free again for any explorer that senses it.
    edge AttachLead -> Approach
        select j in 0..M - 1
        when j != target and committed[target] == 1 and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do mem := target, mem_x := ox[target], mem_y := oy[target], leader[target] := -1, committed[target] := 0, attached[target] := 0, target := j, committed[j] := committed[j] + 1
        priority mu(j, x, y)
        kind reallocation

    edge AttachLead -> Transport
        when attached[target] >= k[target]
        do c := 0, trip := goal_dist(ox[target], oy[target]) / speed, heading := goal_heading(ox[target], oy[target])
        kind allocation

    // Allocation: the object is within reach.  Choice: the paper attaches "when the
    // object is within the robot's sensor range"; we attach on contact (within reach), so
    // the carriers sit around the object when the transport starts.
    edge Approach -> Attach
        when dist(x, y, ox[target], oy[target]) <= reach
        do attached[target] := attached[target] + 1
        kind allocation

    // Reallocation: an approacher of object i takes a better offer for object j; it
    // resigns from i by giving its place back.  (An edge has one sync, here offer[j]?,
    // so the resignation is the counter update rather than a resign[i]! message.)
    edge Approach -> Approach
        select j in 0..M - 1
        when j != target and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do committed[target] := committed[target] - 1, target := j, committed[j] := committed[j] + 1
        priority mu(j, x, y)
        kind reallocation

    // Reallocation: an approacher senses an object nobody leads, worth more than its
    // current role, and becomes its leader; it resigns from its old object.
    edge Approach -> AttachLead
        select j in 0..M - 1
        when j != target and leader[j] == -1 and not delivered[j] and dist(x, y, ox[j], oy[j]) <= sense and mu(j, x, y) - mu(target, x, y) > tau
        on resign[target]!
        do committed[target] := committed[target] - 1, target := j, leader[j] := id, committed[j] := committed[j] + 1, attached[j] := attached[j] + 1, c := offer_period
        kind reallocation

    // Reallocation: an attacher takes a better offer, detaching and resigning as above.
    edge Attach -> Approach
        select j in 0..M - 1
        when j != target and committed[j] < k[j] and mu(j, x, y) - mu(target, x, y) > tau
        on offer[j]?
        do committed[target] := committed[target] - 1, attached[target] := attached[target] - 1, target := j, committed[j] := committed[j] + 1
        priority mu(j, x, y)
        kind reallocation

    // Allocation: enough robots are attached; leader and attachers leave together.
    edge Attach -> Transport
        when attached[target] >= k[target]
        do c := 0, trip := goal_dist(ox[target], oy[target]) / speed, heading := goal_heading(ox[target], oy[target])
        kind allocation

    // Allocation: the object is delivered; it now lies at the centre of the goal square.
    // A robot that remembers an object heads back towards it first (only the first leg
    // of its walk).
    edge Transport -> Explore
        when c >= trip
        do delivered[target] := true, ox[target] := goal_size / 2, oy[target] := goal_size / 2, target := -1, mem := -1, c := 0, heading := if mem >= 0 then atan2(mem_y - y, mem_x - x) else uniform(0, 2 * pi)
        kind allocation
}

system {
    robots: Robot[N]
    goal: forall j in 0..M - 1: delivered[j]
}
