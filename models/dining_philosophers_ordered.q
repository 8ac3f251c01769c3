// Queries of models/dining_philosophers_ordered.ha:
//     hyauto verify models/dining_philosophers_ordered.ha -q models/dining_philosophers_ordered.q
A[] not deadlock                         // satisfied: the last philosopher takes its right fork first
E<> phil[0].Eat                          // satisfied
A[] not (phil[0].Eat and phil[1].Eat)    // satisfied: neighbours share fork 1
