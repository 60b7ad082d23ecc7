# Robot footprints in base_link [m], used by the dataset, the models and the planners.
# Vertices in order (either winding); validated on load (>= 3 vertices, no self-intersection).
footprints:
  # Husky A200 body with the manipulator folded: 1.0 x 0.66 m.
  husky_folded: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
  # Same body with the arm outstretched forward: a 0.6 x 0.2 m bar ahead of the bumper.
  husky_arm: [[-0.5, -0.33], [0.5, -0.33], [0.5, -0.10], [1.1, -0.10], [1.1, 0.10], [0.5, 0.10], [0.5, 0.33], [-0.5, 0.33]]
