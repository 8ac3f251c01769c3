// A thermostat keeping a room temperature x between lo and hi.
// Off: the room cools towards 0 at rate a.  On: it heats towards H at rate a.
param a = 0.1
param H = 30
param lo = 18
param hi = 22
param x0 = 20

automaton Thermostat {
    continuous x = x0

    initial mode Off {
        flow x' = -a * x
        invariant x >= lo
    }

    mode On {
        flow x' = a * (H - x)
        invariant x <= hi
    }

    edge turn_on: Off -> On
        when x <= lo

    edge turn_off: On -> Off
        when x >= hi
}

system {
    thermostat: Thermostat()
}
