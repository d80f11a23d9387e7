"""The numerical tools that know neither model: Newton's method (newton), pseudo-arclength continuation
(continuation), root and extremum location (locate), implicit-function sensitivities and Floquet multipliers
(sensitivity), segments and the event-located simulation of a hybrid system (hybrid), integrators
(integrate), compiled CasADi code and its cache (compiled), buffered evaluation (buffered), time and
iteration budgets (budget) and progress bars (progress)."""
