"""Analysis stage: what ctgen says about generated code and models: ``validate`` (every
function against independent references: ``rnea`` in numpy, ``pinocchio_reference``),
``derivatives`` (four routes to every Jacobian), ``audit`` (physical consistency),
``gerschgorin`` and ``robustness`` (Egeland 1986, with ``robustness_plot``) and ``bench``
(timings beside the other formulation, the book's law and Pinocchio)."""
