openapi: 3.0.3
info:
  title: gaitd
  version: "0.1.0"
  description: |
    Geometric gait analysis of three-link swimmers (Purcell's swimmer and the
    perfect-fluid swimmer) over HTTP/JSON.  Conventions: phi1 = theta_middle -
    theta_rear, phi2 = theta_front - theta_middle; the middle link's x axis
    points from the rear joint to the front joint; body velocity xi = +A(phi)
    phidot (rows x, y, theta; columns phi1, phi2); counter-clockwise in the
    (phi1, phi2) plane is the positive gait direction.  Lengths in the caller's
    unit, angles in radians.
servers:
  - url: http://127.0.0.1:8080
paths:
  # PATHS: daemon
  # PATHS: connection and models
  # PATHS: displacement and sweep
  # PATHS: height functions
  # PATHS: optimal gait
components:
  schemas:
    # SCHEMAS: daemon
    # SCHEMAS: connection and models
    # SCHEMAS: displacement and sweep
    # SCHEMAS: height functions
    # SCHEMAS: optimal gait
  responses:
    # RESPONSES: daemon
