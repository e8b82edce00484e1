"""Walking pattern generator: the Herdt linear MPC driven by a heading field.

Modules (pure maths unless noted):

- :mod:`~visiwalk.pg.parameters`: :class:`WalkingParameters` (HRP-2 defaults);
- :mod:`~visiwalk.pg.lipm`: cart-table prediction matrices;
- :mod:`~visiwalk.pg.support`: step timing and the support of predicted samples;
- :mod:`~visiwalk.pg.feet`: soles, CoP regions, reachability polygons;
- :mod:`~visiwalk.pg.orientation`: hip-yaw and field-of-view bounds;
- :mod:`~visiwalk.pg.reference`: constant and heading-field (Eq. 6) references;
- :mod:`~visiwalk.pg.mpc`: both QPs in CasADi (the only CasADi user);
- :mod:`~visiwalk.pg.generator`: one closed-loop MPC iteration;
- :mod:`~visiwalk.pg.walk`: :func:`~visiwalk.pg.walk.simulate` (heading fields) and
  :func:`~visiwalk.pg.walk.simulate_constant`, returning a ``WalkResult``.
"""
