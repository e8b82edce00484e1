"""Walking pattern generator: the Herdt linear MPC driven by a heading field.

Modules (pure maths unless noted):

- :mod:`~visiwalk.pg.parameters`: :class:`WalkingParameters` (HRP-2 defaults, the map's robot names);
- :mod:`~visiwalk.pg.lipm`: cart-table prediction matrices;
- :mod:`~visiwalk.pg.support`: step timing and the support of predicted samples;
- :mod:`~visiwalk.pg.feet`: soles, CoP regions, reachability polygons;
- :mod:`~visiwalk.pg.orientation`: hip-yaw and field-of-view bounds;
- :mod:`~visiwalk.pg.reference`: constant, heading-field (Eq. 6), approach and stop
  references, and the :class:`~visiwalk.pg.reference.GuidanceField` protocol;
- :mod:`~visiwalk.pg.codegen`: C compiler detection, CasADi code generation, compile cache;
- :mod:`~visiwalk.pg.qp`: a generic parametric QP (compiled data shared, solver state per user);
- :mod:`~visiwalk.pg.formulation`: the Herdt position and orientation QPs (CasADi);
- :mod:`~visiwalk.pg.horizon`: the support of the predicted samples (structure cached as plans);
- :mod:`~visiwalk.pg.packing`: one iteration's numbers written in place into both QPs' parameters;
- :mod:`~visiwalk.pg.records`: what each iteration measured (a log of rows, records on demand);
- :mod:`~visiwalk.pg.generator`: one closed-loop MPC iteration;
- :mod:`~visiwalk.pg.noise`: localisation noise;
- :mod:`~visiwalk.pg.result`, :mod:`~visiwalk.pg.recorder`: the ``WalkResult`` and how it is recorded;
- :mod:`~visiwalk.pg.walk`: :func:`~visiwalk.pg.walk.simulate` (heading fields) and
  :func:`~visiwalk.pg.walk.simulate_constant`, configured by a ``SimulationSettings``.

Only :mod:`codegen`, :mod:`qp` and :mod:`formulation` use CasADi.
"""
