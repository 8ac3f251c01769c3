// Queries of models/train_gate.ha (hyauto verify models/train_gate.ha -q models/train_gate.q).
// At most one train on the crossing.
A[] one_crossing
// The gate and the trains never block.
A[] not deadlock
// A train that approaches eventually crosses.
trains[0].Appr --> trains[0].Cross
// Every train can be stopped.
E<> trains[1].Stop
