// Queries of models/dining_philosophers.ha:
//     hyauto verify models/dining_philosophers.ha -q models/dining_philosophers.q
A[] not deadlock                         // not satisfied: every philosopher holds its left fork
E<> phil[0].Eat                          // satisfied
A[] not (phil[0].Eat and phil[1].Eat)    // satisfied: neighbours share fork 1
A[] not (fork[1].Free and phil[1].Eat)   // satisfied: an eater holds both its forks
