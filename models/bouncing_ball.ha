// A ball dropped from height h0 that bounces with coefficient of restitution e.
// Run with another restitution: hyauto check models/bouncing_ball.ha --param e=0.5
param g = 9.81
param e = 0.8
param h0 = 10

automaton Ball {
    continuous h in [0, inf) = h0
    continuous v = 0

    initial mode Fall {
        flow h' = v, v' = -g
        invariant h >= 0
    }

    // The ball hits the floor moving down: reverse and damp its speed.
    edge bounce: Fall -> Fall
        when h <= 0 and v < 0
        do v := -e * v
}

system {
    ball: Ball()
}
