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

    Besides the API the daemon serves non-API routes, not described here:
    `GET /` redirects to `/dashboard/` (the interactive dashboard), `/docs/` is
    this document rendered by Swagger UI; both are static files embedded in
    the daemon, need no API key, and use only the operations below.
servers:
  - url: /
    description: The daemon serving this document (any host and port)
paths:
  # PATHS: daemon
  /healthz:
    get:
      operationId: getHealth
      security: []   # never needs the API key
      tags: [daemon]
      summary: Liveness and readiness
      description: Never needs the API key.  503 with "ready":false while shutting down.
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      responses:
        "200":
          description: The daemon is up and accepting work.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
              example: {status: ok, live: true, ready: true, version: 0.1.0, queue: {depth: 0, capacity: 64, workers: 2, running: 0}, cache: {mode: memory, state: ok}}
        "503":
          description: Shutting down (live, not ready).
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
              example: {status: shutting_down, live: true, ready: false, version: 0.1.0, queue: {depth: 0, capacity: 64, workers: 2, running: 1}, cache: {mode: memory, state: ok}}
        "400": {$ref: "#/components/responses/BadRequest"}
  /metrics:
    get:
      operationId: getMetrics
      security: []   # never needs the API key
      tags: [daemon]
      summary: Prometheus metrics (text format 0.0.4)
      description: |
        Never needs the API key.  gaitd_requests_total{endpoint,status},
        gaitd_request_duration_seconds (histogram by endpoint), gaitd_queue_depth,
        gaitd_jobs_running, gaitd_connections_suspended, gaitd_cache_hits_total,
        gaitd_cache_misses_total, gaitd_cache_front_hits_total, gaitd_cache_stores_total,
        gaitd_cache_evictions_total, gaitd_cache_errors_total, gaitd_cache_bytes,
        gaitd_cache_degraded, gaitd_jobs_submitted_total, gaitd_jobs_rejected_total,
        gaitd_jobs_expired_total, gaitd_jobs_cancelled_total,
        gaitd_jobs_late_results_dropped_total, gaitd_blob_hits_total, gaitd_blob_misses_total,
        gaitd_cancellations_total{cause}, gaitd_connections_closed_total{reason},
        gaitd_requests_refused_total{reason}, gaitd_computations_total,
        gaitd_requests_coalesced_total (requests that waited for an identical
        request's computation already queued or running instead of their own),
        gaitd_minpert_fields_solved_total, gaitd_minpert_fields_shared_total.
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      responses:
        "200":
          description: Metrics.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            text/plain:
              schema: {type: string}
              example: |
                # HELP gaitd_queue_depth Jobs waiting for a worker.
                # TYPE gaitd_queue_depth gauge
                gaitd_queue_depth 0
        "400": {$ref: "#/components/responses/BadRequest"}
  /openapi.yaml:
    get:
      operationId: getOpenApiDocument
      security: []   # never needs the API key
      tags: [daemon]
      summary: This document, as built into the daemon
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      responses:
        "200":
          description: The OpenAPI document.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/yaml:
              schema: {type: string}
              example: "openapi: 3.0.3\n"
        "400": {$ref: "#/components/responses/BadRequest"}
  # PATHS: connection and models
  /v1/models:
    get:
      operationId: listModels
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [models]
      summary: Model types, their parameters and presets, and the conventions
      description: |
        Every model type with its parameters (name, unit, default, valid range,
        description), the presets with all their parameters and eta =
        l_outer / l_middle, and the sign and angle conventions of every answer.
      parameters:
        - {$ref: "#/components/parameters/IfNoneMatch"}
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: The model catalogue.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ModelCatalogue"}
              examples:
                purcell: {$ref: "#/components/examples/ModelCatalogueAnswer"}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /v1/connection:
    post:
      operationId: computeConnection
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [models]
      summary: Local connection A(phi) at a list of shapes
      description: |
        xi = (v_x, v_y, omega) = +A(phi) phidot (no minus sign; GeometricSystemPlotter's
        A is minus ours); rows x, y, theta; columns phi1, phi2.  Exact values and,
        with "derivatives": true, exact first partial derivatives.  At most 100000
        shapes per request (422 on /shapes beyond).  A shape that is not a pair of
        finite numbers is a 422 naming it ("/shapes/3" or "/shapes/3/1").  Computed
        in the worker pool and cached like every compute endpoint.

        With "metric": true the answer also carries the metric on shape space,
        G(phi) = M_ss - M_bs^T M_bb^-1 M_bs (2x2, symmetric positive definite),
        the Schur complement of the body block of M = sum_i J_i^T K_i J_i: for
        Purcell's swimmer phidot^T G phidot is the power dissipated by the whole
        body moving with xi = A phidot; for the perfect fluid (1/2) phidot^T G phidot
        is the kinetic energy of bodies plus fluid.  Units: those of the link
        tensors times length^2 (Purcell c_t L^3, perfect fluid rho L^4), per rad^2.
        G does not depend on the body frame; it is computed from the blocks of M
        in the requested frame, so every frame answers the same G.  With
        "derivatives": true also dG_dphi1 and dG_dphi2 (exact).  A model whose G is
        not positive definite is a 422 naming /model.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/ConnectionRequest"}
            example: {"model": {"preset": "purcell"}, "shapes": [[0, 0], [0.5, -0.5]]}
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/Prefer"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: |
            A (and its derivatives) for every shape, in order.  With Accept: text/csv
            (preferred over application/json by q-value) the answer is CSV (RFC 4180,
            text/csv; charset=utf-8; header=present, CRLF line ends), one row per shape:
            phi1, phi2, A_<r>_<k> (row r = x, y, theta; column k = 1, 2 for phi1, phi2),
            then with derivatives dA_dphi1_<r>_<k> and dA_dphi2_<r>_<k>, then with metric
            G_<i><j>, and with both dG_dphi1_<i><j> and dG_dphi2_<i><j>; every number in
            its shortest round-trip form.  The CSV has its own ETag; both forms carry
            Vary: Accept.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ConnectionResponse"}
              examples:
                purcell: {$ref: "#/components/examples/ConnectionAnswer"}
            text/csv:
              schema: {type: string, description: "The table of the answer (Accept: text/csv; see the description)."}
              example: "phi1,phi2,A_x_1,A_x_2,A_y_1,A_y_2,A_theta_1,A_theta_2\r\n0.0,0.0,0.0,0.0,-0.16666666666666666,-0.16666666666666666,0.2592592592592593,-0.2592592592592593\r\n"
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
        "504": {$ref: "#/components/responses/GatewayTimeout"}
  # PATHS: displacement and sweep
  /v1/displacement:
    post:
      operationId: computeDisplacement
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [displacement]
      summary: Net displacement of one gait cycle (exact, BVI, cBVI)
      description: |
        exact: the reconstruction g' = g xi, xi = A(phi(s)) phi'(s), integrated on SE(2)
        with CVODE (Adams) from the identity at the gait's start, side by side for
        squares and polylines; error below 1e-9 (1 + |g|) at the default tolerances.
        bvi: the raw line integral of A dphi (no exponential).  cbvi: exp of the
        winding-number-weighted area integral of DA = dA + [A1, A2] (the bracket sign
        for xi = +A phidot; the paper's dA - [A1, A2] is for xi = -A phidot).  Every
        method works in every frame; "error" is each approximation minus exact.
        cBVI of loops wider than 2.5 rad in the middle and com_mean frames is summed
        from the Fourier series of DA on the torus of joint angles (closed forms for
        circles, ellipses, squares and linear polylines): its cost does not grow with
        the amplitude.  In the minimum-perturbation frame it is integrated cell by
        cell of the field's grid (a few ms for loops within the field's region).
        Where only the direct area quadrature applies (a smooth gait too long for the
        series' boundary sum, or a minimum-perturbation grid coarser than 0.5 rad), a
        loop wider than 2 pi is a 422 limit_exceeded naming cBVI.  A 504's
        detail names the method that was running.
        Computed in the worker pool and cached.

        With "costs": true the answer also carries what the gait costs under the
        metric G of /v1/connection (phi' = dphi/ds, s the gait's parameter):
        metric_length L = oint sqrt(phi'^T G phi') ds (independent of the
        parametrisation); coordinate_length = oint |phi'| ds; efficiency = |x| / L,
        x the exact net displacement's x in the requested frame (the "exact" x,
        same start point and direction); and, for a cycle of period T ("period",
        default 1, in (0, 1e9]), the least cost over every time law s(t):
        energy_per_cycle = L^2 / T, the least energy dissipated per cycle, when
        phidot^T G phidot is a dissipated power (Purcell's swimmer), or
        kinetic_action = L^2 / (2 T), the least action int_0^T (1/2) phidot^T G phidot dt
        (energy x time), when it is twice a kinetic energy (the perfect fluid).
        Either is reached exactly at constant power (constant kinetic energy):
        by Cauchy-Schwarz L = int (dl/dt) dt <= sqrt(T int (dl/dt)^2 dt), with
        equality only for dl/dt = L / T.  time_law lists [t, s] of that law,
        t(s) = T l(s) / L with l(s) the metric length up to s, at s = i/(n-1), n the
        request's samples (or 65 without).  Lengths are adaptive Gauss-Kronrod
        quadratures along the gait's own parametrisation, segment by segment, to the
        request's rtol.  "period" without "costs": true is a 422 naming /period.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/DisplacementRequest"}
            example: {"model": {"preset": "purcell"}, "gait": {"type": "circle", "amplitude": 1, "phase": 0.7853981633974483}}
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/Prefer"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: The methods asked for, their errors against exact, and the request echo.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/DisplacementResponse"}
              examples:
                purcell: {$ref: "#/components/examples/DisplacementAnswer"}
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
        "504": {$ref: "#/components/responses/GatewayTimeout"}
  /v1/sweep:
    post:
      operationId: computeSweep
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [displacement]
      summary: Net displacement against amplitude for circle or square gaits (the paper's Fig. 2)
      description: |
        Centred at "center"; circles start at "phase" (default pi/4, on the diagonal, where
        a centred gait moves purely along x), squares at their first corner.  The extrema
        of the exact x are refined beyond the grid as roots of dx/da (variational
        equation, Brent, 1e-9 in amplitude) and the zero crossings by Brent on x (1e-9 in
        amplitude).  For Purcell's swimmer and counter-clockwise circles the first
        extremum is a minimum of x, then the reversal, then a maximum (the paper's Fig. 2
        mirrored by our sign conventions).
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/SweepRequest"}
            example: {"model": {"preset": "purcell"}, "family": "circle", "amplitudes": {"from": 0.5, "to": 2.5, "count": 5}}
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/Prefer"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: |
            Per-amplitude results for each method, extrema and zero crossings.  With
            Accept: text/csv (preferred over application/json by q-value) the answer is
            CSV (RFC 4180, text/csv; charset=utf-8; header=present, CRLF line ends), one
            row per amplitude: amplitude, then <method>_x, <method>_y, <method>_theta for
            each method answered (exact, bvi, cbvi); every number in its shortest
            round-trip form.  The CSV has its own ETag; both forms carry Vary: Accept.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SweepResponse"}
              examples:
                purcell: {$ref: "#/components/examples/SweepAnswer"}
            text/csv:
              schema: {type: string, description: "The table of the answer (Accept: text/csv; see the description)."}
              example: "amplitude,exact_x,exact_y,exact_theta\r\n0.5,-0.045899908699915094,0.0,0.0\r\n1.0,-0.15384247295197784,0.0,0.0\r\n"
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
        "504": {$ref: "#/components/responses/GatewayTimeout"}
  # PATHS: height functions
  /v1/height-functions:
    post:
      operationId: computeHeightFunctions
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [height functions]
      summary: Height functions H_x, H_y, H_theta on a grid, with zero-level curves and junctions
      description: |
        H = DA = dA + [A1, A2] (xi = +A phidot; the theta component has no bracket), the
        integrand of the cBVI, from the exact derivatives of the connection, in any frame
        (DA' = Ad(beta^-1) DA).  height.<c>[j][i] is H_c at (phi1[i], phi2[j]): one inner
        array per phi2 row.  zero_level.<c> lists the zero-level curves (marching squares,
        asymptotic decider, vertices refined to the exact zero on their grid edge; closed
        curves run counter-clockwise and do not repeat their first point), with each closed
        curve's enclosed integral
        of H (O(h^4) cell quadrature: cubic rule on grid values inside, degree-5 rule on
        polygon-clipped cells), and the junctions: saddles
        of H (Newton on grad H = 0) with |H| <= junction_tolerance (default 5% of max |H_c|
        on the grid; the value used is in tolerances.junction_abs).  At most 1001 nodes per
        axis and 1001 x 1001 values per answer (counts x components), 413 beyond.  In frame
        minimum_perturbation the grid must lie inside frame_options.region (422 otherwise).
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/HeightFunctionsRequest"}
            example: {"model": {"preset": "purcell"}, "components": ["x"], "grid": {"phi1": {"from": -2.5, "to": 2.5, "count": 5}, "phi2": {"from": -2.5, "to": 2.5, "count": 5}}}
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/Prefer"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: |
            The height functions.  With Accept: text/csv (preferred over
            application/json by q-value) the answer is CSV (RFC 4180, text/csv;
            charset=utf-8; header=present, CRLF line ends), one row per grid node (phi2
            rows in order, phi1 within each): phi1, phi2, then H_<c> for each component
            answered, in the request's order; every number in its shortest round-trip
            form.  The CSV has its own ETag; both forms carry Vary: Accept.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/HeightFunctionsAnswer"}
              examples:
                purcell: {$ref: "#/components/examples/HeightFunctionsAnswer"}
            text/csv:
              schema: {type: string, description: "The table of the answer (Accept: text/csv; see the description)."}
              example: "phi1,phi2,H_x\r\n-2.5,-2.5,-0.045047724493171466\r\n2.5,-2.5,-0.05146042367996456\r\n-2.5,2.5,-0.05146042367996456\r\n2.5,2.5,-0.045047724493171466\r\n"
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
        "504": {$ref: "#/components/responses/GatewayTimeout"}
  # PATHS: optimal gait
  /v1/optimal-gait:
    post:
      operationId: computeOptimalGait
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [optimal gait]
      summary: Displacement-optimal symmetric gaits by Pontryagin's maximum principle
      description: |
        Singular-arc PMP shooting (the paper's section "Optimal control using
        PMP", with the corrected Psi) in the middle-link frame: a quarter gait
        from the diagonal phi1 = phi2 to the anti-diagonal phi1 = -phi2, shot
        on lambda3(t_f) = 0 over phi1(0); with "bound" b, arcs along |phi_j| = b
        entered at a CVODE root and left where Psi = 0, the multiplier nu >= 0
        checked on each; a bounded search also shoots the corner family
        (the gait crosses the diagonal at (b, b) and starts along phi1 = b,
        unknown lambda3(0), scanned at `samples` excesses s tau/(1 - tau) over
        its singular value Psi/D_theta at (b, b), s = max(1, |Psi/D_theta|),
        and bisected toward failing neighbours), which is where the optimum sits when the bound
        cuts the unbounded gait (small b: the square).  The residual is scanned at `search.samples` starts in
        `search.phi1_0` (2..400, default 24 over [0.1, 3.5], or up to b - 0.01
        with a bound) and every sign change is refined by Brent: each root is a
        solution, ranked by displacement x (largest first).  The full gait is
        assembled from the quarter by the equal-outer-link symmetries (so it
        needs links[0] = links[2]) and re-integrated exactly along the
        extremal's own smooth arcs (the quarter's dense record and its
        symmetry images, the integrator restarted only at the arc junctions,
        where the gait has its only kinks; `displacement`, within ~1e-10 of
        the quarter's `displacement_quarter` at the default tolerances); x > 0
        in the reported direction (cw: the forward gait; ccw: the reversed
        gait).  The best circle and square of the comparison depend on the
        model, the amplitude limit (the bound, or the larger of 3.5 and the
        search's upper end), the directions and the displacement tolerances
        only: they are computed once per such key and kept in the daemon's
        store, so later requests with that key pay only for the shooting.
        A range without a solution is a 200 whose `failures` say why (arc
        returned to the diagonal, left the region |phi| < 6.5, A^2 + B^2 -> 0,
        multiplier negative, residual without sign change or jumping).
        `points` (16..8000, default 512) is the number of gait points (plus
        arc junctions).  With "compare_zero_level": true each solution carries
        the Hausdorff distance to the nearest zero-level curve of H_x in
        `frame` (default minimum_perturbation) and each failure the nearest
        junction.

        "objective": "efficiency" finds the gait of largest x per metric
        length L (the metric G of /v1/costs) by two methods: "direct",
        NLopt SLSQP over doubly symmetric polar Fourier loops with the exact
        objective (spectral quadrature of the reconstruction) and its exact
        adjoint gradient, harmonics added until converged; "pmp", Newton on
        phi1(0), lambda1(0) = -lambda2(0), lambda3(0) and rho against
        H(0) = 0, lambda3(T) = 0, lambda1(T) = lambda2(T) and x/T = rho
        (u = G^-1 w / sqrt(w^T G^-1 w), time = metric length), seeded from
        the direct optimum; "both" (default) reports each and their
        agreement.  The answer adds the most efficient circle and square,
        the displacement optimum's efficiency and a local check.
        "objective": "pareto" returns `count` gaits of the front.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/OptimalGaitRequest"}
            example: {"model": {"preset": "purcell"}, "bound": 3.2, "points": 16, "search": {"samples": 4}}
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {$ref: "#/components/parameters/Prefer"}
        - {$ref: "#/components/parameters/AcceptEncoding"}
      responses:
        "200":
          description: Every extremal found and every failure met.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            X-Cache: {$ref: "#/components/headers/X-Cache"}
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
            Content-Encoding: {$ref: "#/components/headers/Content-Encoding"}
            Vary: {$ref: "#/components/headers/Vary"}
          content:
            application/json:
              schema:
                oneOf:
                  - {$ref: "#/components/schemas/OptimalGaitResponse"}
                  - {$ref: "#/components/schemas/OptimalGaitEfficiencyResponse"}
                  - {$ref: "#/components/schemas/OptimalGaitParetoResponse"}
              examples:
                purcell: {$ref: "#/components/examples/OptimalGaitAnswer"}
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
        "504": {$ref: "#/components/responses/GatewayTimeout"}
  # PATHS: jobs
  /v1/jobs:
    post:
      operationId: createJob
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [jobs]
      summary: Start a parameter study as an asynchronous job
      description: |
        A study varies members of one ordinary request to a compute endpoint
        (any of POST /v1/connection, /v1/displacement, /v1/sweep,
        /v1/height-functions, /v1/optimal-gait).  Each entry of `vary` names a
        JSON pointer into `request` (a missing object member is created, an
        array element must exist) and either explicit `values` or a range
        `from`, `to`, `count` with `scale` linear (default) or log.  `combine`
        "grid" (default: every combination, the first pointer changing
        slowest) or "zip" (the i-th values together; lists of one length).
        Every combination is validated by the endpoint before the job exists:
        one invalid combination refuses the whole study with a 422 naming the
        item ("item", "params", "field" = "/study/request" + the member).  At
        most --jobs-max-items items (default 10000; 422 too_many_items beyond)
        and --jobs-max queued or running jobs (default 16; 503 too_many_jobs
        beyond).  Items already in the answer cache are answered at once (a
        repeated study is finished in its 202); the others run on at most
        --jobs-workers workers (default max(1, workers - 1)), after any
        interactive request, each with the --deadline-ms budget.  Any compute
        endpoint also accepts `Prefer: respond-async` and then answers 202
        with a job of one item (kind "request") and `Preference-Applied:
        respond-async`.

        `{"continuation": {...}}` instead starts a continuation (kind
        "continuation"): the branches of PMP extremals of an optimal-gait
        `request` followed over one `parameter` (`bound`, Purcell's
        `drag_ratio`, the perfect fluid's `aspect_ratio`, or `eta`, the
        outer/middle link ratio with the middle link kept) from `from` to
        `to` by pseudo-arclength continuation on (shooting unknown,
        parameter), steps at most `max_step` (default a twentieth of the
        range), the shooting residual rescanned at every `max_step` of the
        parameter for new branches.  Folds, branch ends (with the quarter's
        failure as cause) and arc-sequence changes are located by bisection
        to 1e-7 in the parameter.  One item, run with the --deadline-ms
        budget; every accepted point and event is streamed as an NDJSON
        line while it runs; DELETE cancels it like any job.
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - {$ref: "#/components/schemas/JobStudyRequest"}
                - {$ref: "#/components/schemas/JobContinuationRequest"}
            example: {"study": {"endpoint": "/v1/optimal-gait", "request": {"model": {"preset": "purcell"}}, "vary": [{"pointer": "/model/drag_ratio", "from": 1.1, "to": 10, "count": 20, "scale": "log"}]}}
      responses:
        "202": {$ref: "#/components/responses/JobAccepted"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/UnprocessableEntity"}
        "503": {$ref: "#/components/responses/ServiceUnavailable"}
    get:
      operationId: listJobs
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [jobs]
      summary: List jobs, newest first
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - {name: limit, in: query, required: false, description: "Jobs per page (1..100)", schema: {type: integer, minimum: 1, maximum: 100, default: 20}}
        - {name: offset, in: query, required: false, description: "Jobs skipped (newest first)", schema: {type: integer, minimum: 0, default: 0}}
      responses:
        "200":
          description: One page of jobs; `next` is the link of the next page (null on the last).
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/JobList"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /v1/jobs/{id}:
    parameters:
      - {name: id, in: path, required: true, description: "The job's id (Location of its 202)", schema: {type: string}}
    get:
      operationId: getJob
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [jobs]
      summary: A job's status and progress
      description: |
        `progress.fraction` is (finished items + the running items' own
        fractions, reported by their computations) / items; it never
        decreases and is 1 when the job succeeded.  `eta_s` extrapolates the
        elapsed time (null until there is progress).  Finished jobs are kept
        --jobs-ttl-s seconds (default 7 days) after they end (`expires`).
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      responses:
        "200":
          description: The job.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
    delete:
      operationId: deleteJob
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [jobs]
      summary: Cancel a queued or running job, or delete a finished one
      description: |
        A queued or running job becomes cancelled (200, the job): no further
        item starts, and a running item stops at its computation's next
        budget check; nothing of a cancelled item is cached.  A finished job
        (succeeded, failed or cancelled) is deleted with its results (204).
        A job is cancelled only by DELETE, shutdown or expiry, never because
        the client that created it went away.
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
      responses:
        "200":
          description: The job, now cancelled.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "204":
          description: The finished job and its results were deleted.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
  /v1/jobs/{id}/results:
    parameters:
      - {name: id, in: path, required: true, description: "The job's id", schema: {type: string}}
    get:
      operationId: getJobResults
      security: [{bearerAuth: []}, {apiKeyHeader: []}]
      tags: [jobs]
      summary: The items of a job with their answers or problems
      description: |
        By Accept: application/json (default) all items in index order;
        application/x-ndjson one item per line in the order items finish,
        streamed while the job runs (the answer ends when the job has
        finished); text/csv one row per item in index order: the varied
        pointers' values, then one column per `fields` pointer into the
        item's answer (empty when absent), then the item's status.  The
        results are served as CSV whatever other endpoints do with text/csv.
        A continuation has one item whose answer is a ContinuationAnswer;
        its NDJSON is one ContinuationPoint or ContinuationEvent per line
        as they are accepted, and its CSV one row per point (branch,
        family, goal, parameter, phi1_0, lambda3_0, corner_lambda3_excess,
        x, direction, arcs, on_grid).
      parameters:
        - {$ref: "#/components/parameters/XRequestId"}
        - name: fields
          in: query
          required: false
          description: Comma-separated JSON pointers into each item's answer (CSV only), e.g. /solutions/0/phi1_0,/solutions/0/displacement/x
          schema: {type: string}
      responses:
        "200":
          description: The items.
          headers:
            X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/JobResults"}
            application/x-ndjson:
              schema: {type: string, description: "One JobItem (JSON) per line"}
            text/csv:
              schema: {type: string, description: "RFC 4180, header line first, CRLF line ends"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
components:
  schemas:
    # SCHEMAS: daemon
    Problem:
      description: |
        Every error answer (RFC 9457, Content-Type application/problem+json).
        "type" is "urn:gaitd:problem:<slug>" with a stable snake_case slug; each slug has
        one status and the title of that status: malformed_json (400), unauthorized (401),
        not_found (404), method_not_allowed (405), not_acceptable (406), payload_too_large and grid_too_large
        (413), unsupported_media_type (415); invalid_request, invalid_field, missing_field,
        unknown_member, unknown_preset, out_of_range, too_large, too_many_shapes,
        outside_frame_region, invalid_argument, did_not_converge, singular and
        limit_exceeded (422); internal (500, out of memory included); cancelled,
        queue_full and shutting_down (503); deadline_exceeded (504).  "status" equals the
        HTTP status.
        "field" is the JSON pointer of the offending input member when there is one.
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string, pattern: "^urn:gaitd:problem:[a-z][a-z0-9_]*$", example: "urn:gaitd:problem:invalid_argument"}
        title: {type: string, example: "Unprocessable Content"}
        status: {type: integer, example: 422}
        detail: {type: string, example: "must be a number in [1e-06, 1000000]"}
        field: {type: string, description: JSON pointer of the offending member, example: "/model/links/1"}
        instance: {type: string, description: The request path, example: "/v1/connection"}
        item: {type: integer, description: "POST /v1/jobs: index of the invalid combination"}
        params: {type: object, additionalProperties: true, description: "POST /v1/jobs: its varied values"}
        item_field: {type: string, description: "POST /v1/jobs: the offending member inside the item's request"}
    Health:
      type: object
      required: [status, live, ready, version, queue, cache]
      properties:
        status: {type: string, enum: [ok, shutting_down]}
        live: {type: boolean}
        ready: {type: boolean}
        version: {type: string}
        queue:
          type: object
          properties:
            depth: {type: integer}
            capacity: {type: integer}
            workers: {type: integer}
            running: {type: integer}
        cache:
          type: object
          properties:
            mode: {type: string, enum: [file, memory, "off"]}
            state: {type: string, enum: [ok, degraded, "off"]}
        jobs:
          type: object
          description: Where asynchronous jobs live; memory means they are lost at exit.
          properties:
            store: {type: string, enum: [file, memory]}
            persistent: {type: boolean}
    # SCHEMAS: connection and models
    Model:
      description: |
        A swimmer model: {"preset": name} alone, {"type": ..., parameters...}, or a
        preset with explicit parameters that override it ("type", if given, must
        agree with the preset).  Members of the other model type, or unknown ones,
        are a 422 naming them.  Answers echo the model with every parameter filled
        in (and "preset" when one was named).
      type: object
      anyOf: [{required: [preset]}, {required: [type]}]
      additionalProperties: false
      properties:
        preset: {type: string, enum: [purcell, perfect_fluid_eta_1_3, perfect_fluid_eta_1_2]}
        type: {type: string, enum: [purcell, perfect_fluid]}
        links:
          description: "[rear, middle, front] lengths in the caller's unit, each in [1e-6, 1e6], longest at most 1000 x shortest; default [1, 1, 1]."
          type: array
          minItems: 3
          maxItems: 3
          items: {type: number, minimum: 1.0e-6, maximum: 1.0e+6}
        drag_coefficient: {type: number, minimum: 1.0e-9, maximum: 1.0e+9, default: 1, description: "purcell: c_t, longitudinal drag per unit length"}
        drag_ratio: {type: number, minimum: 0.01, maximum: 100, default: 2, description: "purcell: c_n / c_t"}
        aspect_ratio: {type: number, minimum: 0.001, maximum: 1, default: 0.2, description: "perfect_fluid: alpha = b/a of the elliptical links"}
        fluid_density: {type: number, minimum: 1.0e-6, maximum: 1.0e+6, default: 1, description: "perfect_fluid: rho_fluid"}
        body_density: {type: number, minimum: 1.0e-6, maximum: 1.0e+6, description: "perfect_fluid: rho_body; defaults to fluid_density"}
    ModelEcho:
      description: |
        The model an answer was computed for: the type with every parameter filled in,
        and "preset" when the request named one ("eta" = l_outer / l_middle in the
        GET /v1/models preset list only).
      oneOf:
        - {$ref: "#/components/schemas/PurcellModelEcho"}
        - {$ref: "#/components/schemas/PerfectFluidModelEcho"}
      discriminator:
        propertyName: type
        mapping:
          purcell: "#/components/schemas/PurcellModelEcho"
          perfect_fluid: "#/components/schemas/PerfectFluidModelEcho"
    PurcellModelEcho:
      type: object
      required: [type, links, drag_coefficient, drag_ratio]
      additionalProperties: false
      properties:
        type: {type: string, enum: [purcell]}
        preset: {type: string, enum: [purcell, perfect_fluid_eta_1_3, perfect_fluid_eta_1_2]}
        links: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
        drag_coefficient: {type: number}
        drag_ratio: {type: number}
        eta: {type: number}
    PerfectFluidModelEcho:
      type: object
      required: [type, links, aspect_ratio, fluid_density, body_density]
      additionalProperties: false
      properties:
        type: {type: string, enum: [perfect_fluid]}
        preset: {type: string, enum: [purcell, perfect_fluid_eta_1_3, perfect_fluid_eta_1_2]}
        links: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
        aspect_ratio: {type: number}
        fluid_density: {type: number}
        body_density: {type: number}
        eta: {type: number}
    Tolerances:
      description: How an answer was computed (method and accuracy note).
      type: object
      required: [note]
      properties:
        method: {type: string}
        note: {type: string}
    Frame:
      description: |
        Body frame beta(phi), the new frame's pose in the middle-link frame (h = g beta):
        A' = Ad(beta^-1) A + beta^-1 dbeta/dphi.  middle: the middle link's centre and
        direction; com_mean: length-weighted centroid of the link centres and
        length-weighted mean link angle (not exactly the centre of mass for unequal
        perfect-fluid links); minimum_perturbation: grid-based, see frame_options.
      type: string
      enum: [middle, com_mean, minimum_perturbation]
      default: middle
    Connection3x2:
      description: "[[A_x1, A_x2], [A_y1, A_y2], [A_theta1, A_theta2]]"
      type: array
      minItems: 3
      maxItems: 3
      items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
    ConnectionRequest:
      type: object
      required: [model, shapes]
      additionalProperties: false
      properties:
        model: {$ref: "#/components/schemas/Model"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only (422 with another frame) (region, grid); see the height-functions section"}
        shapes:
          type: array
          minItems: 1
          maxItems: 100000
          items: {type: array, minItems: 2, maxItems: 2, items: {type: number}, description: "[phi1, phi2] in radians"}
        derivatives: {type: boolean, default: false, description: "also answer dA_dphi1 and dA_dphi2 (and dG_dphi1, dG_dphi2 with metric)"}
        metric: {type: boolean, default: false, description: "also answer the shape-space metric G at each shape"}
    Metric2x2:
      description: "[[G_11, G_12], [G_21, G_22]], symmetric"
      type: array
      minItems: 2
      maxItems: 2
      items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
    ConnectionResponse:
      type: object
      required: [model, frame, A, tolerances, version]
      properties:
        model: {$ref: "#/components/schemas/ModelEcho"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only: the region and grid used"}
        A: {type: array, items: {$ref: "#/components/schemas/Connection3x2"}}
        dA_dphi1: {type: array, items: {$ref: "#/components/schemas/Connection3x2"}, description: "derivatives: true only"}
        dA_dphi2: {type: array, items: {$ref: "#/components/schemas/Connection3x2"}, description: "derivatives: true only"}
        G: {type: array, items: {$ref: "#/components/schemas/Metric2x2"}, description: "metric: true only; the same in every frame"}
        dG_dphi1: {type: array, items: {$ref: "#/components/schemas/Metric2x2"}, description: "metric and derivatives: true only"}
        dG_dphi2: {type: array, items: {$ref: "#/components/schemas/Metric2x2"}, description: "metric and derivatives: true only"}
        tolerances: {allOf: [{$ref: "#/components/schemas/Tolerances"}], required: [method, note], description: "method: exact (middle and com_mean: values and derivatives exact up to rounding), or exact connection with a grid-based frame (minimum_perturbation)"}
        version: {type: string, example: connection-2}
    ModelParameter:
      type: object
      required: [name, unit, default, range, description]
      properties:
        name: {type: string}
        unit: {type: string}
        default: {oneOf: [{type: number}, {type: array, items: {type: number}, minItems: 3, maxItems: 3}], description: "number, or [rear, middle, front] for links"}
        range: {type: object, required: [min, max], properties: {min: {type: number}, max: {type: number}}}
        max_length_ratio: {type: number}
        description: {type: string}
    ModelCatalogue:
      type: object
      required: [models, presets, conventions, tolerances, version]
      properties:
        models:
          type: array
          items:
            type: object
            required: [type, description, parameters]
            properties:
              type: {type: string, enum: [purcell, perfect_fluid]}
              description: {type: string}
              parameters: {type: array, items: {$ref: "#/components/schemas/ModelParameter"}}
        presets:
          type: array
          description: every preset with all its parameters, its name and eta = l_outer / l_middle
          items:
            allOf:
              - {$ref: "#/components/schemas/ModelEcho"}
              - {required: [preset, eta]}
        conventions: {type: object, additionalProperties: {type: string}}
        tolerances: {$ref: "#/components/schemas/Tolerances"}
        version: {type: string}
    # SCHEMAS: displacement and sweep
    Point2:
      type: array
      minItems: 2
      maxItems: 2
      items: {type: number, minimum: -100, maximum: 100}
    Direction:
      type: string
      enum: [ccw, cw]
      default: ccw
      description: counter-clockwise in the (phi1, phi2) plane is positive; cw runs the same curve backwards from the same start
    CircleGait:
      type: object
      required: [type, amplitude]
      additionalProperties: false
      properties:
        type: {type: string, enum: [circle]}
        amplitude: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 100, description: "radius r: phi = c + r (cos(2 pi s + phase), sin(2 pi s + phase)) for ccw"}
        center: {$ref: "#/components/schemas/Point2"}
        direction: {$ref: "#/components/schemas/Direction"}
        phase: {type: number, default: 0.7853981633974483, minimum: -1000, maximum: 1000, description: "start angle; default pi/4, the diagonal, as on /v1/sweep"}
    EllipseGait:
      type: object
      required: [type, radii]
      additionalProperties: false
      properties:
        type: {type: string, enum: [ellipse]}
        radii: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 100}}
        rotation: {type: number, default: 0, minimum: -1000, maximum: 1000, description: "angle of the first axis from phi1"}
        center: {$ref: "#/components/schemas/Point2"}
        direction: {$ref: "#/components/schemas/Direction"}
        phase: {type: number, default: 0.7853981633974483, minimum: -1000, maximum: 1000, description: "start angle; default pi/4, the diagonal, as on /v1/sweep"}
    SquareGait:
      type: object
      required: [type, half_width]
      additionalProperties: false
      properties:
        type: {type: string, enum: [square]}
        half_width: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 100, description: "ccw through (c1+a, c2+a), (c1-a, c2+a), (c1-a, c2-a), (c1+a, c2-a), starting at the first corner; corners are never integrated across"}
        center: {$ref: "#/components/schemas/Point2"}
        direction: {$ref: "#/components/schemas/Direction"}
    FourierSeries:
      type: object
      additionalProperties: false
      properties:
        a0: {type: number, default: 0}
        cos: {type: array, maxItems: 64, items: {type: number}, description: "cos[k-1] multiplies cos(2 pi k s)"}
        sin: {type: array, maxItems: 64, items: {type: number}}
    FourierGait:
      type: object
      required: [type, phi1, phi2]
      additionalProperties: false
      properties:
        type: {type: string, enum: [fourier]}
        phi1: {$ref: "#/components/schemas/FourierSeries"}
        phi2: {$ref: "#/components/schemas/FourierSeries"}
    PolylineGait:
      type: object
      required: [type, points]
      additionalProperties: false
      properties:
        type: {type: string, enum: [polyline]}
        points:
          type: array
          minItems: 3
          maxItems: 10001
          description: "closed automatically (a last point equal to the first is dropped); at least 3 distinct, at most 10000; consecutive points must differ; s proportional to chord length"
          items: {$ref: "#/components/schemas/Point2"}
        interpolation: {type: string, enum: [linear, spline], default: linear, description: "spline: periodic cubic spline through the points"}
    Gait:
      description: A closed curve phi(s), s in [0, 1), in the (phi1, phi2) shape plane (radians).
      oneOf:
        - {$ref: "#/components/schemas/CircleGait"}
        - {$ref: "#/components/schemas/EllipseGait"}
        - {$ref: "#/components/schemas/SquareGait"}
        - {$ref: "#/components/schemas/FourierGait"}
        - {$ref: "#/components/schemas/PolylineGait"}
      discriminator:
        propertyName: type
        mapping:
          circle: "#/components/schemas/CircleGait"
          ellipse: "#/components/schemas/EllipseGait"
          square: "#/components/schemas/SquareGait"
          fourier: "#/components/schemas/FourierGait"
          polyline: "#/components/schemas/PolylineGait"
    DisplacementMethods:
      type: array
      minItems: 1
      items: {type: string, enum: [exact, bvi, cbvi]}
    DisplacementTolerance:
      type: object
      additionalProperties: false
      description: "rtol/atol of CVODE and of the quadratures, each in (0, 1e-3]; raised to the floors rtol 1e-13, atol 1e-15"
      properties:
        rtol: {type: number, default: 1.0e-11, minimum: 0, exclusiveMinimum: true, maximum: 1.0e-3}
        atol: {type: number, default: 1.0e-12, minimum: 0, exclusiveMinimum: true, maximum: 1.0e-3}
    Pose:
      type: object
      required: [x, y, theta]
      properties:
        x: {type: number}
        y: {type: number}
        theta: {type: number}
    DisplacementRequest:
      type: object
      required: [model, gait]
      additionalProperties: false
      properties:
        model: {$ref: "#/components/schemas/Model"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only (422 with another frame)"}
        gait: {$ref: "#/components/schemas/Gait"}
        methods: {allOf: [{$ref: "#/components/schemas/DisplacementMethods"}], default: [exact, bvi, cbvi]}
        tolerance: {$ref: "#/components/schemas/DisplacementTolerance"}
        samples: {type: integer, minimum: 0, maximum: 10000, not: {enum: [1]}, default: 0, description: "0, or n >= 2 trajectory points at s = i/(n-1)"}
        costs: {type: boolean, default: false, description: "also answer the costs of the gait"}
        period: {type: number, minimum: 1.0e-9, maximum: 1.0e+9, default: 1, description: "period T of the cycle for the least energy or action; only with costs: true"}
    LeastCost:
      type: object
      required: [period, value, time_law]
      additionalProperties: false
      properties:
        period: {type: number, description: "T"}
        value: {type: number, description: "L^2 / T (energy_per_cycle) or L^2 / (2 T) (kinetic_action)"}
        time_law:
          type: array
          description: "[t, s] rows of the constant-power time law, from [0, 0] to [T, 1]"
          items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
    GaitCosts:
      type: object
      required: [metric_length, coordinate_length, efficiency]
      additionalProperties: false
      description: "exactly one of energy_per_cycle (dissipative models) and kinetic_action (models whose metric is twice a kinetic energy)"
      oneOf: [{required: [energy_per_cycle]}, {required: [kinetic_action]}]
      properties:
        metric_length: {type: number, description: "L = oint sqrt(phi'^T G phi') ds, in sqrt(units of G) rad"}
        coordinate_length: {type: number, description: "oint |phi'| ds, rad"}
        efficiency: {type: number, description: "|x| / L"}
        energy_per_cycle: {$ref: "#/components/schemas/LeastCost"}
        kinetic_action: {$ref: "#/components/schemas/LeastCost"}
    DisplacementResponse:
      type: object
      required: [model, frame, gait, methods, tolerance, version]
      properties:
        exact: {$ref: "#/components/schemas/Pose"}
        bvi: {$ref: "#/components/schemas/Pose"}
        cbvi: {$ref: "#/components/schemas/Pose"}
        cbvi_twist: {allOf: [{$ref: "#/components/schemas/Pose"}], description: "the area integral itself (cbvi = exp of it)"}
        error:
          type: object
          description: approximation minus exact, when exact was asked
          additionalProperties: false
          properties:
            bvi: {$ref: "#/components/schemas/Pose"}
            cbvi: {$ref: "#/components/schemas/Pose"}
        samples:
          type: array
          description: "samples: n >= 2 only"
          items:
            type: object
            required: [s, phi1, phi2, x, y, theta]
            properties:
              s: {type: number}
              phi1: {type: number}
              phi2: {type: number}
              x: {type: number}
              y: {type: number}
              theta: {type: number}
        costs: {allOf: [{$ref: "#/components/schemas/GaitCosts"}], description: "costs: true only"}
        stats: {type: object, required: [steps, rhs_evals, quarter_symmetry], description: "exact only: CVODE work; quarter_symmetry is true when one quarter cycle was integrated and the cycle assembled by the swimmer's symmetries (equal outer links, middle frame, centred circle from the diagonal or centred square)", properties: {steps: {type: integer}, rhs_evals: {type: integer}, quarter_symmetry: {type: boolean}}}
        model: {$ref: "#/components/schemas/ModelEcho"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only: the region and grid used"}
        gait: {$ref: "#/components/schemas/Gait"}
        methods: {$ref: "#/components/schemas/DisplacementMethods"}
        tolerance: {$ref: "#/components/schemas/DisplacementToleranceUsed"}
        version: {type: string, example: displacement-7}
    DisplacementToleranceUsed:
      type: object
      required: [rtol, atol, max_steps, rtol_floor, atol_floor]
      properties: {rtol: {type: number}, atol: {type: number}, max_steps: {type: integer}, rtol_floor: {type: number}, atol_floor: {type: number}}
    SweepRequest:
      type: object
      required: [model, family, amplitudes]
      additionalProperties: false
      properties:
        model: {$ref: "#/components/schemas/Model"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only (422 with another frame)"}
        family: {type: string, enum: [circle, square]}
        direction: {$ref: "#/components/schemas/Direction"}
        center: {$ref: "#/components/schemas/Point2"}
        phase: {type: number, default: 0.7853981633974483, description: circles only (a 422 for squares)}
        amplitudes:
          type: object
          required: [from, to, count]
          additionalProperties: false
          properties:
            from: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 100}
            to: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 100}
            count: {type: integer, minimum: 1, maximum: 2000, description: "evenly spaced, both ends included; from < to unless count is 1 (from > to is a 422 naming /amplitudes/from: amplitudes are swept upward)"}
        methods: {allOf: [{$ref: "#/components/schemas/DisplacementMethods"}], default: [exact], description: "exact is always computed and echoed (the extrema and zero crossings are of the exact x)"}
        tolerance: {$ref: "#/components/schemas/DisplacementTolerance"}
    PoseSeries:
      type: object
      required: [x, y, theta]
      properties:
        x: {type: array, items: {type: number}}
        y: {type: array, items: {type: number}}
        theta: {type: array, items: {type: number}}
    SweepResponse:
      type: object
      required: [amplitude, exact, extrema, zero_crossings, model, frame, family, direction, center, amplitudes, methods, tolerance, version]
      properties:
        amplitude: {type: array, items: {type: number}}
        exact: {$ref: "#/components/schemas/PoseSeries"}
        bvi: {$ref: "#/components/schemas/PoseSeries"}
        cbvi: {$ref: "#/components/schemas/PoseSeries"}
        extrema:
          type: array
          items:
            type: object
            required: [amplitude, x, kind]
            properties:
              amplitude: {type: number}
              x: {type: number}
              kind: {type: string, enum: [min, max]}
        zero_crossings: {type: array, items: {type: number}, description: amplitudes where the exact x changes sign}
        model: {$ref: "#/components/schemas/ModelEcho"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only: the region and grid used"}
        family: {type: string, enum: [circle, square]}
        direction: {$ref: "#/components/schemas/Direction"}
        center: {$ref: "#/components/schemas/Point2"}
        phase: {type: number, description: circles only}
        amplitudes: {type: object, required: [from, to, count], properties: {from: {type: number}, to: {type: number}, count: {type: integer}}}
        methods: {$ref: "#/components/schemas/DisplacementMethods"}
        tolerance: {$ref: "#/components/schemas/DisplacementToleranceUsed"}
        version: {type: string, example: sweep-5}
    # SCHEMAS: height functions
    FrameOptions:
      type: object
      description: |
        Options of frame "minimum_perturbation" only (422 with any other frame).  The frame
        is defined on the region only; shapes outside it are a 422.  Defaults: region
        +-2.5 rad for Purcell's swimmer, +-3 rad for the perfect fluid; grid 41.
      additionalProperties: false
      properties:
        region:
          type: object
          additionalProperties: false
          properties:
            phi1: {type: array, items: {type: number, minimum: -12.6, maximum: 12.6}, minItems: 2, maxItems: 2, description: "[lo, hi], hi - lo >= 0.01 rad"}
            phi2: {type: array, items: {type: number, minimum: -12.6, maximum: 12.6}, minItems: 2, maxItems: 2, description: "[lo, hi], hi - lo >= 0.01 rad"}
        grid: {type: integer, minimum: 5, maximum: 201, default: 41, description: nodes per side}
    GridAxis:
      type: object
      additionalProperties: false
      properties:
        from: {type: number, minimum: -100, maximum: 100}
        to: {type: number, minimum: -100, maximum: 100, description: greater than from}
        count: {type: integer, minimum: 2, maximum: 1001, default: 101}
    HeightFunctionsRequest:
      type: object
      additionalProperties: false
      required: [model]
      properties:
        model: {$ref: "#/components/schemas/Model"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {$ref: "#/components/schemas/FrameOptions"}
        grid:
          type: object
          description: Default per axis is the frame region (minimum_perturbation) or +-2.5 (Purcell) / +-3 (perfect fluid), 101 nodes.
          additionalProperties: false
          properties:
            phi1: {$ref: "#/components/schemas/GridAxis"}
            phi2: {$ref: "#/components/schemas/GridAxis"}
        components:
          type: array
          items: {type: string, enum: [x, y, theta]}
          minItems: 1
          uniqueItems: true
          default: [x, y, theta]
        zero_level: {type: boolean, default: true}
        junction_tolerance: {type: number, minimum: 0, description: "absolute |H| of a saddle to count as a junction; default 5% of max |H|"}
    ZeroLevelCurve:
      type: object
      required: [points, closed, integral]
      properties:
        points: {type: array, items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}}
        closed: {type: boolean}
        integral: {type: number, nullable: true, description: "iint H over the enclosed region (closed curves), else null"}
    Junction:
      type: object
      required: [phi, value, hessian_eigenvalues]
      properties:
        phi: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        value: {type: number}
        hessian_eigenvalues: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "ascending, opposite signs"}
    HeightFunctionsAnswer:
      type: object
      required: [model, frame, phi1, phi2, height, tolerances, version]
      properties:
        model: {$ref: "#/components/schemas/ModelEcho"}
        frame: {$ref: "#/components/schemas/Frame"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only: the region and grid used"}
        phi1: {type: array, items: {type: number}}
        phi2: {type: array, items: {type: number}}
        height:
          type: object
          description: per component, height.<c>[j][i] at (phi1[i], phi2[j])
          additionalProperties: {type: array, items: {type: array, items: {type: number}}}
        zero_level:
          type: object
          description: "zero_level: true only; per component asked for"
          additionalProperties:
            type: object
            required: [curves, junctions]
            properties:
              curves: {type: array, items: {$ref: "#/components/schemas/ZeroLevelCurve"}}
              junctions: {type: array, items: {$ref: "#/components/schemas/Junction"}}
        tolerances:
          type: object
          required: [junction_abs, junction_rel_default, vertex_edge_tol, integral_rule]
          properties:
            junction_abs: {type: object, additionalProperties: {type: number}, description: "per component: the |H| bound a saddle must meet to be a junction"}
            junction_rel_default: {type: number, description: "default junction tolerance relative to max |H_c|"}
            vertex_edge_tol: {type: number, description: "tolerance of the zero-level vertex refinement on its grid edge"}
            integral_rule: {type: string}
        version: {type: string}
    # SCHEMAS: optimal gait
    OptimalGaitRequest:
      type: object
      required: [model]
      additionalProperties: false
      properties:
        model: {type: object, description: "{\"preset\": ...} or {\"type\": ..., parameters}; equal outer links"}
        bound: {type: number, nullable: true, minimum: 0.001, maximum: 6.5, description: "joint bound b (|phi_i| <= b), null for none"}
        search:
          type: object
          additionalProperties: false
          properties:
            phi1_0: {type: array, items: {type: number, minimum: 0, exclusiveMinimum: true, maximum: 6.5}, minItems: 2, maxItems: 2, description: "[lo, hi], 0 < lo < hi <= bound; hi = bound reads as up to the bound: the interior scan ends at b - min(0.01, 0.1 b) and the start on the bound is the corner family (the answer echoes the range scanned)"}
            samples: {type: integer, minimum: 2, maximum: 400, default: 24}
        tolerance:
          type: object
          additionalProperties: false
          properties:
            rtol: {type: number, default: 1.0e-10, minimum: 1.0e-13, maximum: 1.0e-4, description: "CVODE, shooting"}
            atol: {type: number, default: 1.0e-12, minimum: 1.0e-15, maximum: 1.0e-4}
            phi1_0: {type: number, default: 1.0e-10, minimum: 1.0e-13, maximum: 1.0e-3, description: "Brent tolerance on phi1(0) (rad)"}
            displacement_rtol: {type: number, minimum: 1.0e-13, maximum: 1.0e-3, description: "exact re-integration (displacement defaults)"}
            displacement_atol: {type: number, minimum: 1.0e-15, maximum: 1.0e-3}
        points: {type: integer, minimum: 16, maximum: 8000, default: 512}
        compare_zero_level: {type: boolean, default: false}
        frame: {type: string, enum: [middle, com_mean, minimum_perturbation], default: minimum_perturbation, description: "frame of the zero-level comparison only"}
        frame_options: {allOf: [{$ref: "#/components/schemas/FrameOptions"}], description: "minimum_perturbation only (422 with another frame)"}
        objective: {type: string, enum: [displacement, efficiency, pareto], default: displacement, description: "displacement: the PMP above (its answer does not mention the member); efficiency: largest x per metric length L; pareto: the front max x under L <= L0. search, tolerance, compare_zero_level, frame and frame_options apply to displacement only (422 naming them otherwise)"}
        method: {type: string, enum: [pmp, direct, both], default: both, description: "efficiency and pareto only (422 with displacement): the PMP shooting (seeded from the direct optimum), the direct NLopt optimisation over Fourier gaits, or both with their agreement"}
        count: {type: integer, minimum: 2, maximum: 64, default: 8, description: "pareto only (422 otherwise): points of the front"}
    OptimalGaitEfficiencyResponse:
      type: object
      description: "objective efficiency. efficiency, x, length and phi1_0 are the PMP's when it ran, else the direct method's; points and gait are the direct Fourier loop (x > 0 in `direction`), exact its re-integration as /v1/displacement computes it."
      required: [objective, method, model, bound, bound_active, efficiency, x, length, phi1_0, direction, points, gait, exact, direct, pmp, agreement, comparison, local_optimality, version]
      properties:
        objective: {type: string, enum: [efficiency]}
        method: {type: string, enum: [pmp, direct, both]}
        model: {$ref: "#/components/schemas/ModelEcho"}
        bound: {type: number, nullable: true}
        bound_active: {type: boolean, description: "the unbounded optimum leaves |phi_j| <= bound: the direct method is rerun with the bound at its nodes and the PMP carried to the bound by continuation"}
        displacement_frame: {type: string, enum: [middle]}
        efficiency: {type: number}
        x: {type: number}
        length: {type: number, description: "metric length L"}
        phi1_0: {type: number, description: "where the gait crosses the diagonal phi1 = phi2"}
        direction: {type: string, enum: [cw, ccw]}
        points: {type: array, items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}}
        gait: {type: object, description: "the polyline gait object /v1/displacement accepts"}
        exact: {type: object, required: [x, length, efficiency], properties: {x: {type: number}, length: {type: number}, efficiency: {type: number}, method: {type: string}}}
        direct:
          type: object
          nullable: true
          description: "null for method pmp (its seed is in `seed`)"
          properties:
            efficiency: {type: number}
            x: {type: number}
            length: {type: number}
            phi1_0: {type: number}
            family: {type: string, enum: [symmetric, general]}
            harmonics: {type: integer}
            harmonics_needed: {type: integer, description: "the count one more harmonic step no longer changes (efficiency 1e-10 relative, phi1(0) 1e-7)"}
            converged: {type: boolean, description: "harmonics_needed < harmonics (false when the cap of 24 was reached, e.g. with an active bound)"}
            refinement: {type: array, items: {type: object, properties: {harmonics: {type: integer}, objective: {type: number}}}, description: "the optimum's objective per harmonic count run"}
            nodes: {type: integer}
            coefficients: {type: array, items: {type: number}, description: "r(psi) = sum_m a_m cos(2 m psi), phi = r (cos psi e_u + sin psi e_v), e_u = (1, 1)/sqrt 2, e_v = (1, -1)/sqrt 2"}
            evaluations: {type: integer}
            net_rotation: {type: number}
            max_abs_phi: {type: number}
            optimiser: {type: string}
        seed: {type: object, description: "method pmp: the direct optimum the shooting started from"}
        pmp:
          type: object
          nullable: true
          description: "with an active bound: the bounded extremal, start \"diagonal\" (costate_jump, joint, bound_value, arc [entry, exit], arc_times, unbounded_max, continuation_steps) or \"corner\" (phi1_0 = b, lambda2_0, bound_multiplier_0, joint, bound_value, arc, arc_times, unbounded_phi1_0), served only when no feasible direct gait is more efficient; null when neither family gives it (pmp_note)"
          properties:
            efficiency: {type: number, description: "rho"}
            x: {type: number}
            length: {type: number}
            phi1_0: {type: number}
            start: {type: string, enum: [diagonal, corner], description: "with an active bound: where the quarter starts, (a, a) inside the bound or the corner (b, b)"}
            lambda1_0: {type: number, description: "lambda1(0) = -lambda2(0) (the corner start: independent)"}
            lambda2_0: {type: number, description: "corner start only"}
            bound_multiplier_0: {type: number, description: "corner start only: the bound's multiplier at the start (>= 0)"}
            lambda3_0: {type: number}
            quarter_end: {type: array, items: {type: number}}
            residuals: {type: object, properties: {hamiltonian_0: {type: number}, lambda3_tf: {type: number}, lambda1_minus_lambda2_tf: {type: number}, x_over_t_minus_rho: {type: number}}}
            hamiltonian_tf: {type: number}
            max_residual: {type: number}
            newton_iterations: {type: integer}
            integrations: {type: integer}
        pmp_note: {type: string}
        agreement:
          type: object
          nullable: true
          description: "method both: |rho - efficiency_direct| / efficiency_direct and |phi1_0 difference|, passed when within tolerance (1e-6, 1e-5)"
          properties:
            efficiency_relative: {type: number}
            phi1_0: {type: number}
            x_relative: {type: number}
            tolerance: {type: object, properties: {efficiency_relative: {type: number}, phi1_0: {type: number}}}
            passed: {type: boolean}
        comparison:
          type: object
          required: [best_circle, best_square, displacement_optimum]
          properties:
            best_circle: {type: object, properties: {amplitude: {type: number}, efficiency: {type: number}}}
            best_square: {type: object, properties: {half_width: {type: number, nullable: true}, efficiency: {type: number, nullable: true}}}
            displacement_optimum: {type: object, nullable: true, properties: {phi1_0: {type: number}, x: {type: number}, length: {type: number}, efficiency: {type: number}, method: {type: string}}}
        local_optimality:
          type: object
          required: [passed, max_d_efficiency, tolerance, perturbations]
          properties:
            checked: {type: boolean, description: "some perturbation stayed within the bound"}
            passed: {type: boolean}
            feasible: {type: integer}
            max_d_efficiency: {type: number, nullable: true}
            tolerance: {type: number}
            perturbations: {type: array, items: {type: object}}
            method: {type: string}
        version: {type: string}
    OptimalGaitParetoResponse:
      type: object
      description: "objective pareto: count gaits maximising x under L <= max_length, max_length from the efficiency optimum's L to the displacement optimum's (direct method, symmetric family); pmp_checks: two interior points by the fixed-length PMP (eta the multiplier of the length constraint)"
      required: [objective, method, model, bound, count, front, pmp_checks, monotone, ends, version]
      properties:
        objective: {type: string, enum: [pareto]}
        method: {type: string, enum: [pmp, direct, both]}
        model: {$ref: "#/components/schemas/ModelEcho"}
        bound: {type: number, nullable: true}
        count: {type: integer}
        front: {type: array, items: {type: object, required: [max_length, x, length, efficiency, phi1_0], properties: {max_length: {type: number}, x: {type: number}, length: {type: number}, efficiency: {type: number}, phi1_0: {type: number}, harmonics: {type: integer}, coefficients: {type: array, items: {type: number}}}}}
        pmp_checks: {type: array, items: {type: object, properties: {index: {type: integer}, multiplier: {type: number}, x_pmp: {type: number}, length_pmp: {type: number}, phi1_0_pmp: {type: number}, x_relative_difference: {type: number}}}}
        monotone: {type: boolean}
        ends: {type: object}
        version: {type: string}
    OptimalGaitArc:
      type: object
      required: [kind, t_entry, t_exit, entry, exit]
      properties:
        kind: {type: string, enum: [singular, on_bound]}
        t_entry: {type: number, description: "path length along the quarter (|u| = 1)"}
        t_exit: {type: number}
        entry: {type: array, items: {type: number}}
        exit: {type: array, items: {type: number}}
        joint: {type: integer, description: "on_bound: the joint held at the bound"}
        bound_value: {type: number}
        nu_min: {type: number, description: "on_bound: multiplier of the bound (>= 0 at a maximum)"}
        nu_max: {type: number}
        nu_nonnegative: {type: boolean}
        tangent_min: {type: number, description: "singular: min sqrt(A^2+B^2) relative to its maximum on the arc"}
        psi_max: {type: number}
    OptimalGaitSolution:
      type: object
      required: [phi1_0, start, corner_lambda3_excess, direction, displacement, displacement_quarter, quarter, arcs, points, gait, path_length, best_circle, best_square, checks, local_optimality]
      properties:
        phi1_0: {type: number, description: "where the gait crosses the diagonal (= bound for a corner start)"}
        start: {type: string, enum: [diagonal, corner], description: "singular arc from (phi1_0, phi1_0), or along phi1 = b from the corner (b, b)"}
        corner_lambda3_excess: {type: number, nullable: true, description: "corner start: lambda3(0) beyond its singular value (the shooting unknown)"}
        direction: {type: string, enum: [cw, ccw], description: "traversal with x > 0"}
        displacement: {allOf: [{$ref: "#/components/schemas/Pose"}], description: "exact re-integration of the gait {x, y, theta} along the extremal's own arcs (not the `points` polyline, whose chord error is up to ~1e-8 at 512 points), middle frame, from (phi1_0, phi1_0)"}
        displacement_quarter: {allOf: [{$ref: "#/components/schemas/Pose"}], description: "(4 x_quarter, 0, 0) from the symmetry"}
        quarter: {type: object, required: [path_length, end, x, y, theta], description: "the quarter gait: its length, end point on the anti-diagonal and displacement", properties: {path_length: {type: number}, end: {type: array, items: {type: number}, minItems: 2, maxItems: 2}, x: {type: number}, y: {type: number}, theta: {type: number}}}
        arcs: {type: array, items: {$ref: "#/components/schemas/OptimalGaitArc"}}
        points: {type: array, items: {type: array, items: {type: number}}}
        gait: {allOf: [{$ref: "#/components/schemas/PolylineGait"}], description: "polyline gait object accepted unchanged by POST /v1/displacement"}
        path_length: {type: number}
        best_circle: {$ref: "#/components/schemas/OptimalGaitBestGait"}
        best_square: {$ref: "#/components/schemas/OptimalGaitBestGait"}
        checks:
          type: object
          description: "the necessary conditions as numbers (null when not finite; nu_min null without an on-bound arc)"
          required: [residual_lambda3_tf, lambda3_0, lambda1_plus_lambda2_at_start, lambda1_minus_lambda2_at_end, end_at_corner, lambda3_minus_y_deviation, costate_consistency, end_crossing_angle, nu_min, displacement_agreement]
          properties:
            residual_lambda3_tf: {type: number, nullable: true}
            lambda3_0: {type: number, nullable: true}
            lambda1_plus_lambda2_at_start: {type: number, nullable: true}
            lambda1_minus_lambda2_at_end: {type: number, nullable: true}
            end_at_corner: {type: boolean}
            lambda3_minus_y_deviation: {type: number, nullable: true}
            costate_consistency: {type: number, nullable: true}
            end_crossing_angle: {type: number, nullable: true}
            nu_min: {type: number, nullable: true}
            displacement_agreement: {type: number, nullable: true, description: "|displacement.x - displacement_quarter.x|"}
        local_optimality:
          type: object
          description: "symmetric radial bumps, exact dx for each; passed when none increases x"
          required: [checked, passed, max_dx, tolerance, perturbations, method]
          properties:
            checked: {type: boolean}
            passed: {type: boolean}
            max_dx: {type: number}
            tolerance: {type: number}
            perturbations: {type: array, items: {type: object, required: [mode, eps, dx], properties: {mode: {type: integer}, eps: {type: number}, dx: {type: number}}}}
            representation: {type: string, enum: [polyline, resampled_spline, half_loop, fourier, arcs], description: "how the checked loops are integrated: arcs (gaits the bumps do not clip: the extremal's own arcs bumped, the quarter integrated, the loop's x = 4 x1 by the symmetry; dx within 4e-10 of the polyline check), fourier (smooth gaits: the Fourier series of the gait's vertices, dx within 1e-10 of the polyline check), resampled_spline (256 vertices, dx within 2e-10), half_loop (linear gaits: the half closed by the diagonal chord, which moves by exactly x/2), or the polyline itself"}
            points: {type: integer, description: "vertices of the checked loops (0 for arcs)"}
            harmonics: {type: integer, description: "fourier: harmonics per coordinate (0 otherwise)"}
            x_unperturbed: {type: number, description: "exact x of the unperturbed loop in this representation (whole-loop value); each dx is against it"}
            method: {type: string}
        zero_level:
          type: object
          description: "compare_zero_level only: Hausdorff distance (rad) to the nearest zero-level curve of H_x (all null, with a note, when there is none)"
          required: [hausdorff, curve_index, closed]
          properties:
            hausdorff: {type: number, nullable: true}
            curve_index: {type: integer, nullable: true}
            closed: {type: boolean, nullable: true}
            loop_integral: {type: number, nullable: true}
            note: {type: string}
    OptimalGaitBestGait:
      description: "best_circle / best_square: the best centred circle (square) of the same direction, null when none"
      type: object
      nullable: true
      required: [amplitude, direction, displacement, at_amplitude_limit, pmp_margin]
      properties:
        amplitude: {type: number}
        direction: {type: string, enum: [cw, ccw]}
        displacement: {$ref: "#/components/schemas/Pose"}
        at_amplitude_limit: {type: boolean, description: "the best amplitude is the largest allowed (the bound)"}
        pmp_margin: {type: number, description: "the solution's x minus this gait's x"}
    OptimalGaitFailure:
      type: object
      required: [kind, direction, phi1_0, location, value, message, closest_approach]
      properties:
        kind: {type: string, enum: [tangent_undefined, left_region, returned_to_diagonal, length_limit, integrator_failure, start_singular, nu_negative, exit_outward, too_many_arcs, bad_corner, no_sign_change, residual_discontinuity]}
        direction: {type: string, nullable: true, enum: [cw, ccw, null], description: "bounded searches: the direction being maximised (null for the unbounded diagonal family)"}
        phi1_0: {type: array, items: {type: number}, description: "[lo, hi] of the starts concerned"}
        location: {type: array, nullable: true, items: {type: number}}
        value: {type: number, nullable: true}
        message: {type: string}
        closest_approach: {type: object, nullable: true, description: "phi and tangent_ratio: where sqrt(A^2+B^2) was smallest (relative to its maximum on the arc) on the failing arcs", required: [phi, tangent_ratio], properties: {phi: {type: array, nullable: true, items: {type: number}, minItems: 2, maxItems: 2}, tangent_ratio: {type: number, nullable: true}}}
        nearest_junction: {type: object, nullable: true, description: "compare_zero_level only: the H_x junction nearest the closest approach (phi, value, distance)", required: [phi, value, distance], properties: {phi: {type: array, nullable: true, items: {type: number}, minItems: 2, maxItems: 2}, value: {type: number, nullable: true}, distance: {type: number, nullable: true}}}
    OptimalGaitResponse:
      type: object
      required: [solutions, failures, scan, model, frame, displacement_frame, bound, search, tolerance, points, compare_zero_level, quarters_integrated, version]
      properties:
        solutions: {type: array, items: {$ref: "#/components/schemas/OptimalGaitSolution"}}
        failures: {type: array, items: {$ref: "#/components/schemas/OptimalGaitFailure"}}
        scan: {type: array, items: {type: object, required: [phi1_0, lambda3_0, residual, outcome, direction], properties: {phi1_0: {type: number}, lambda3_0: {type: number, nullable: true}, residual: {type: number, nullable: true}, outcome: {type: string}, direction: {type: string, nullable: true, enum: [cw, ccw, null]}}}, description: "diagonal family: phi1_0, lambda3_0 (poles where D_theta = 0 on the diagonal), residual (null when the quarter failed), outcome, direction"}
        model: {$ref: "#/components/schemas/ModelEcho"}
        frame: {type: string, enum: [middle, com_mean, minimum_perturbation]}
        displacement_frame: {type: string, enum: [middle]}
        bound: {type: number, nullable: true}
        search: {type: object, required: [phi1_0, samples], properties: {phi1_0: {type: array, items: {type: number}, minItems: 2, maxItems: 2}, samples: {type: integer}}}
        tolerance:
          type: object
          required: [rtol, atol, phi1_0, displacement_rtol, displacement_atol]
          properties:
            rtol: {type: number}
            atol: {type: number}
            phi1_0: {type: number}
            displacement_rtol: {type: number}
            displacement_atol: {type: number}
            scan_rtol: {type: number, description: "CVODE rtol of the residual scan"}
            tangent_ratio: {type: number, description: "sqrt(A^2+B^2) relative to its arc maximum below which the tangent counts as undefined"}
            max_angle: {type: number, description: "|phi| beyond which an arc has left the region"}
        points: {type: integer}
        compare_zero_level: {type: boolean}
        zero_level:
          type: object
          description: "compare_zero_level only: the H_x zero set used (curves summarised by their point count)"
          required: [component, frame, region, grid, curves, junctions]
          properties:
            component: {type: string, enum: [x]}
            frame: {type: string, enum: [middle, com_mean, minimum_perturbation]}
            region: {type: object, required: [phi1, phi2], properties: {phi1: {type: array, items: {type: number}, minItems: 2, maxItems: 2}, phi2: {type: array, items: {type: number}, minItems: 2, maxItems: 2}}}
            grid: {type: integer}
            curves: {type: array, items: {type: object, required: [points, closed, integral], properties: {points: {type: integer}, closed: {type: boolean}, integral: {type: number, nullable: true}}}}
            junctions: {type: array, items: {type: object, required: [phi, value], properties: {phi: {type: array, nullable: true, items: {type: number}, minItems: 2, maxItems: 2}, value: {type: number, nullable: true}}}}
        quarters_integrated: {type: integer}
        version: {type: string}
    # SCHEMAS: jobs
    JobStudyRequest:
      type: object
      required: [study]
      additionalProperties: false
      properties:
        study:
          type: object
          required: [endpoint, request]
          additionalProperties: false
          properties:
            endpoint: {type: string, example: /v1/optimal-gait}
            request: {type: object, description: "An ordinary request to `endpoint`"}
            vary:
              type: array
              items:
                type: object
                required: [pointer]
                additionalProperties: false
                properties:
                  pointer: {type: string, pattern: "^/", example: /model/drag_ratio}
                  values: {type: array, minItems: 1, items: {}}
                  from: {type: number}
                  to: {type: number}
                  count: {type: integer, minimum: 1}
                  scale: {type: string, enum: [linear, log], default: linear}
            combine: {type: string, enum: [grid, zip], default: grid}
    JobContinuationRequest:
      type: object
      required: [continuation]
      additionalProperties: false
      properties:
        continuation:
          type: object
          required: [request, parameter]
          additionalProperties: false
          properties:
            request: {type: object, description: "A POST /v1/optimal-gait request (its bound is ignored when the bound is the parameter)"}
            parameter:
              type: object
              required: [name, from, to]
              additionalProperties: false
              properties:
                name: {type: string, enum: [bound, drag_ratio, aspect_ratio, eta]}
                from: {type: number}
                to: {type: number, description: "!= from; either direction"}
            max_step: {type: number, description: "Largest step along a branch in (unknown, parameter), and the rescan spacing; (to - from) / 2000 .. |to - from|, default |to - from| / 20"}
            local_check: {type: boolean, default: false, description: "Build each point's gait and run the local optimality check of /v1/optimal-gait (x is then the exact re-integration)"}
            zero_level: {type: boolean, default: true, description: "Report where a saddle of H_x (minimum-perturbation coordinates, the default frame options) crosses 0: the zero-level set's topology changes there.  Not for the bound (H_x does not depend on it)"}
            max_points: {type: integer, minimum: 1, maximum: 20000, default: 20000}
    ContinuationPoint:
      type: object
      required: [type, branch, family, goal, parameter, phi1_0, lambda3_0, x, direction, arcs, jacobian, on_grid]
      properties:
        type: {type: string, enum: [point]}
        branch: {type: integer}
        family: {type: string, enum: [diagonal, corner], description: "The shooting family: start on the diagonal (unknown phi1(0)) or at the corner (b, b) (unknown its lambda3(0) excess)"}
        goal: {type: string, enum: [cw, ccw], description: "The quarter's goal (see /v1/optimal-gait)"}
        parameter: {type: number}
        phi1_0: {type: number, description: "b on the corner family"}
        lambda3_0: {type: number}
        corner_lambda3_excess: {type: number, nullable: true}
        x: {type: number, description: "X: 4 |x| of the quarter (the re-integrated x with local_check)"}
        direction: {type: string, enum: [cw, ccw]}
        arcs: {type: string, description: "Arc sequence: S singular, B<j><+|-> on the bound phi_j = +-b, 'corner' start / end"}
        jacobian: {type: object, properties: {r_u: {type: number}, r_p: {type: number}}, description: "The monitored Jacobian of the residual lambda3(t_f)"}
        tangent: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        step: {type: number}
        corrector_iterations: {type: integer}
        on_grid: {type: boolean, description: "Solved exactly at a rescan value of the parameter"}
        local_optimality: {type: object, nullable: true, additionalProperties: true}
    ContinuationEvent:
      type: object
      required: [type, kind, branch, parameter, bracket, cause, message]
      properties:
        type: {type: string, enum: [event]}
        kind: {type: string, enum: [fold, end, arc_sequence, new_branch, zero_level]}
        branch: {type: integer}
        parameter: {type: number}
        bracket: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        unknown: {type: number}
        cause: {type: string, description: "end: left_region, returned_to_diagonal, nu_negative, exit_outward, tangent_undefined, reached_corner, unknown_reached_zero, other_sign, corrector_failed, ..."}
        before: {type: string}
        after: {type: string}
        message: {type: string}
        location: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "zero_level: the saddle (phi1, phi2)"}
        saddles: {type: integer, description: "zero_level: saddles crossing 0 at this value (mirror images)"}
    ContinuationAnswer:
      type: object
      required: [parameter, max_step, branches, events, points, version]
      properties:
        parameter: {type: object, additionalProperties: true}
        max_step: {type: number}
        model: {type: object, additionalProperties: true}
        branches: {type: array, items: {type: object, additionalProperties: true}}
        events: {type: array, items: {$ref: "#/components/schemas/ContinuationEvent"}}
        points: {type: array, items: {$ref: "#/components/schemas/ContinuationPoint"}}
        rescans: {type: integer}
        quarters_integrated: {type: integer}
        truncated: {type: boolean}
        version: {type: string}
    Job:
      type: object
      required: [id, kind, status, endpoint, request, varied, progress, items, created, started, finished, expires, reason, self, results]
      properties:
        id: {type: string, pattern: "^[0-9a-f]{32}$"}
        kind: {type: string, enum: [study, request, continuation], description: "request: made by Prefer: respond-async; continuation: {\"continuation\": ...}"}
        status: {type: string, enum: [queued, running, succeeded, failed, cancelled], description: "failed: interrupted by a restart (reason says so) or every item failed"}
        endpoint: {type: string}
        request: {type: object, additionalProperties: true, description: "The study as posted ({endpoint, request} for kind request)"}
        varied: {type: array, items: {type: string}, description: "The varied pointers, in column order"}
        progress:
          type: object
          required: [done, total, fraction, phase, eta_s]
          properties:
            done: {type: integer}
            total: {type: integer}
            fraction: {type: number, minimum: 0, maximum: 1}
            phase: {type: string, nullable: true, description: "The running item's phase (scan, refine, ...), or running"}
            eta_s: {type: number, nullable: true}
        items:
          type: object
          required: [succeeded, failed, cancelled, cached]
          properties:
            succeeded: {type: integer}
            failed: {type: integer}
            cancelled: {type: integer}
            cached: {type: integer, description: "Items answered from the answer cache"}
        created: {type: string, format: date-time}
        started: {type: string, format: date-time, nullable: true}
        finished: {type: string, format: date-time, nullable: true}
        expires: {type: string, format: date-time, nullable: true}
        reason: {type: string, nullable: true}
        self: {type: string}
        results: {type: string, description: "Link of the job's results"}
    JobList:
      type: object
      required: [jobs, total, offset, limit, next]
      properties:
        jobs: {type: array, items: {$ref: "#/components/schemas/Job"}}
        total: {type: integer}
        offset: {type: integer}
        limit: {type: integer}
        next: {type: string, nullable: true}
    JobItem:
      type: object
      required: [index, params, status, cached, answer]
      properties:
        index: {type: integer}
        params: {type: object, additionalProperties: true, description: "Varied pointer -> value"}
        status: {type: string, enum: [pending, running, succeeded, failed, cancelled]}
        cached: {type: boolean}
        answer: {type: object, nullable: true, additionalProperties: true, description: "The endpoint's answer, exactly as a direct request gets it"}
        problem: {$ref: "#/components/schemas/Problem"}
    JobResults:
      type: object
      required: [id, status, endpoint, varied, items]
      properties:
        id: {type: string}
        status: {type: string, enum: [queued, running, succeeded, failed, cancelled]}
        endpoint: {type: string}
        varied: {type: array, items: {type: string}}
        items: {type: array, items: {$ref: "#/components/schemas/JobItem"}}
  responses:
    # RESPONSES: daemon
    NotModified:
      description: If-None-Match named this answer's ETag (GET and HEAD only; the gzip form's ETag when gzip is accepted).
      headers:
        ETag: {$ref: "#/components/headers/ETag"}
        X-Cache: {$ref: "#/components/headers/X-Cache"}
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
        Vary: {$ref: "#/components/headers/Vary"}
    BadRequest:
      description: |
        The body is not valid JSON (detail gives line and column), or the
        request is ambiguous or incomplete HTTP: Content-Length together with
        Transfer-Encoding, two Content-Lengths that differ, a Transfer-Encoding
        other than one chunked, or an HTTP/1.1 request without exactly one Host
        (type urn:gaitd:problem:bad_request).
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:malformed_json", "title": "Bad Request", "status": 400, "detail": "the body is not valid JSON: unexpected token near end of file (line 1, column 9)", "instance": "/v1/connection"}
    Unauthorized:
      description: An API key is configured and the request has none or a wrong one.
      headers:
        WWW-Authenticate: {schema: {type: string, example: "Bearer realm=\"gaitd\""}, description: "Bearer realm=\"gaitd\""}
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:unauthorized", "title": "Unauthorized", "status": 401, "detail": "this server needs an API key: send Authorization: Bearer <key> or X-API-Key: <key>", "instance": "/v1/models"}
    NotFound:
      description: No resource at this path.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:not_found", "title": "Not Found", "status": 404, "detail": "no resource at /v1/nothing", "instance": "/v1/nothing"}
    MethodNotAllowed:
      description: The path exists but not with this method; Allow lists its methods.
      headers:
        Allow: {schema: {type: string, example: "POST, OPTIONS"}, description: the path's methods}
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:method_not_allowed", "title": "Method Not Allowed", "status": 405, "detail": "/v1/connection does not accept GET (allowed: POST, OPTIONS)", "instance": "/v1/connection"}
    NotAcceptable:
      description: |
        The request's Accept allows none of the operation's media types: every /v1
        operation answers application/json, /v1/sweep, /v1/height-functions and
        /v1/connection also text/csv.  Accept is read with its q-values (RFC 9110
        12.5.1: the most specific matching range gives a type its weight, q=0 refuses
        it); without Accept, with */* or a tie the answer is JSON.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:not_acceptable", "title": "Not Acceptable", "status": 406, "detail": "/v1/displacement answers only application/json, which the request's Accept does not allow", "instance": "/v1/displacement"}
    PayloadTooLarge:
      description: |
        The body is larger than --max-body, or holds more than --max-json-values
        JSON values (counted as it arrives, before it is parsed).
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:payload_too_large", "title": "Payload Too Large", "status": 413, "detail": "the body has 17000000 bytes; the limit is 16777216", "instance": "/v1/connection"}
    UnsupportedMediaType:
      description: A POST body that is not application/json.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:unsupported_media_type", "title": "Unsupported Media Type", "status": 415, "detail": "the body must be application/json (got text/plain)", "instance": "/v1/connection"}
    UnprocessableEntity:
      description: Valid JSON but a wrong, missing or out-of-range member ("field" names it), or a computation that cannot succeed for this input.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:invalid_field", "title": "Unprocessable Content", "status": 422, "detail": "/shapes/1/1 must be a number", "field": "/shapes/1/1", "instance": "/v1/connection"}
    ServiceUnavailable:
      description: Every worker is busy and the queue is full, or the daemon is shutting down.
      headers:
        Retry-After: {$ref: "#/components/headers/Retry-After"}
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:queue_full", "title": "Service Unavailable", "status": 503, "detail": "all 2 workers are busy and the queue of 64 is full; retry later", "instance": "/v1/displacement"}
    GatewayTimeout:
      description: The computation did not finish within --deadline-ms.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {"type": "urn:gaitd:problem:deadline_exceeded", "title": "Gateway Timeout", "status": 504, "detail": "the computation passed its deadline: the PMP shooting: deadline exceeded", "instance": "/v1/optimal-gait"}
    # RESPONSES: jobs
    JobAccepted:
      description: The job was created; Location is its URL.  With Prefer respond-async, Preference-Applied says so.
      headers:
        X-Request-Id: {$ref: "#/components/headers/X-Request-Id"}
        Location: {$ref: "#/components/headers/Location"}
        Preference-Applied: {$ref: "#/components/headers/Preference-Applied"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Job"}
  headers:
    # HEADERS: daemon
    ETag:
      description: |
        Strong validator of the answer body: the SHA-256 of the canonical request
        (GET: the path) and the body, in hex.  Equal requests get equal ETags.
        The gzip form of an answer (Content-Encoding: gzip) has its own ETag,
        the plain one with -gz before the closing quote.
      schema: {type: string, pattern: '^"[0-9a-f]{64}(-gz)?"$', example: '"1b838b47cdaeb512025636055a2303b63fa642a5c06b76744bfff004aec2a76d"'}
    X-Cache:
      description: HIT when the answer came from the cache (memory or SQLite), MISS when it was computed for this request, BYPASS when the daemon runs with --cache off (computed, nothing looked up or stored), COALESCED when the request arrived while an identical request was queued or being computed and got that computation's answer (single flight, cache on or off; the request whose computation it was says MISS or BYPASS).
      schema: {type: string, enum: [HIT, MISS, BYPASS, COALESCED]}
    X-Request-Id:
      description: |
        The request's id, also in every log line of the request (request_id=...):
        the client's X-Request-Id when it sent a valid one (1 to 128 characters of
        A-Z a-z 0-9 . _ ~ : -), else 32 lowercase hex digits (128 random bits) the
        daemon made.
      schema: {type: string, pattern: '^[A-Za-z0-9._~:-]{1,128}$', example: 0af7651916cd43dd8448eb211c80319c}
    Content-Encoding:
      description: |
        gzip when the answer is sent compressed: answers of at least 2048 bytes to
        a request whose Accept-Encoding allows gzip (zlib level 1; the compressed
        form is made once and cached beside the plain one).  Absent otherwise.
      schema: {type: string, enum: [gzip]}
    Vary:
      description: Accept-Encoding on every answer of at least 2048 bytes (compressed or not), since its form depends on that header; Origin too when --cors-origins lists origins.
      schema: {type: string, example: Accept-Encoding}
    Retry-After:
      description: Seconds after which the request may be retried.
      schema: {type: integer, minimum: 0, example: 1}
    # HEADERS: jobs
    Location:
      description: The URL of the new job, /v1/jobs/{id}.
      schema: {type: string, pattern: "^/v1/jobs/[0-9a-f]{32}$", example: /v1/jobs/b3f55aa5ae621fb9b08d5b86c56589c3}
    Preference-Applied:
      description: respond-async when Prefer respond-async made the answer a job (RFC 7240).
      schema: {type: string, enum: [respond-async]}
  parameters:
    # PARAMETERS: daemon
    XRequestId:
      name: X-Request-Id
      in: header
      required: false
      description: |
        An id of the client's choosing (1 to 128 characters of A-Z a-z 0-9 . _ ~ : -),
        echoed in the answer's X-Request-Id and written in the request's log lines;
        any other value is replaced by a generated id (never refused).
      schema: {type: string, example: 0af7651916cd43dd8448eb211c80319c}
    IfNoneMatch:
      name: If-None-Match
      in: header
      required: false
      description: An ETag of an earlier answer (or a list, or *); a match is a 304 without a body.
      schema: {type: string, example: '"cf7b3bb9f9b69fc8f90dcc391caf74e9c4a22a04ee76b5bab4140a6b5553f63f"'}
    AcceptEncoding:
      name: Accept-Encoding
      in: header
      required: false
      description: gzip (or x-gzip, or *, with a q-value above 0) to receive an answer of at least 2048 bytes compressed (Content-Encoding gzip); smaller answers and requests without it get the plain body.
      schema: {type: string, example: gzip}
    # PARAMETERS: jobs
    Prefer:
      name: Prefer
      in: header
      required: false
      description: respond-async (RFC 7240) makes the request a job of one item, answered 202 (POST /v1/jobs); without it nothing changes.
      schema: {type: string, example: respond-async}
  securitySchemes:
    # Only when the daemon runs with --api-key / GAITD_API_KEY; without one every
    # request is served.  Either scheme carries the same key.
    bearerAuth:
      type: http
      scheme: bearer
      description: "Authorization: Bearer <key>"
    apiKeyHeader:
      type: apiKey
      in: header
      name: X-API-Key
      description: "X-API-Key: <key>"
  examples:
    # EXAMPLES: answers of the daemon to the request examples above
    ModelCatalogueAnswer:
      summary: GET /v1/models
      value:
        models:
        - type: purcell
          description: Purcell's swimmer at low Reynolds number (resistive force theory).  Each link's drag in its own frame
            is diag(c_t L, c_n L, c_n L^3/12) on the (longitudinal, lateral, angular) velocity of its centre, c_n = drag_ratio
            * c_t; zero net force and torque give A = -C_q^-1 C_phi.  A does not depend on drag_coefficient (it scales all
            drag).
          parameters:
          - name: links
            unit: length (the caller's unit)
            default: [1.0, 1.0, 1.0]
            range: {min: 1.0e-06, max: 1000000.0}
            description: Link lengths [rear, middle, front]; any positive lengths, the longest at most max_length_ratio
              times the shortest.
            max_length_ratio: 1000.0
          - name: drag_coefficient
            unit: force / (velocity * length)
            default: 1.0
            range: {min: 1.0e-09, max: 1000000000.0}
            description: c_t, longitudinal drag per unit length.
          - name: drag_ratio
            unit: dimensionless
            default: 2.0
            range: {min: 0.01, max: 100.0}
            description: c_n / c_t, lateral over longitudinal drag.
        - type: perfect_fluid
          description: 'Perfect-fluid swimmer (inviscid potential flow).  Links are ellipses with semi-major axis a = L/2
            along the link and semi-minor b = aspect_ratio * a: mass m = rho_body pi a b, inertia m (a^2 + b^2)/4, added
            mass pi rho_fluid diag(b^2, a^2, (a^2 - b^2)^2/8).  Conservation of momentum from rest gives A = -M_bb^-1 M_bs.'
          parameters:
          - name: links
            unit: length (the caller's unit)
            default: [1.0, 1.0, 1.0]
            range: {min: 1.0e-06, max: 1000000.0}
            description: Link lengths [rear, middle, front]; any positive lengths, the longest at most max_length_ratio
              times the shortest.
            max_length_ratio: 1000.0
          - name: aspect_ratio
            unit: dimensionless
            default: 0.2
            range: {min: 0.001, max: 1.0}
            description: alpha = b/a, semi-minor over semi-major axis.
          - name: fluid_density
            unit: mass / length^2 (planar)
            default: 1.0
            range: {min: 1.0e-06, max: 1000000.0}
            description: rho_fluid.
          - name: body_density
            unit: mass / length^2 (planar)
            default: 1.0
            range: {min: 1.0e-06, max: 1000000.0}
            description: rho_body; when absent it equals fluid_density (neutral buoyancy).
        presets:
        - type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
          eta: 1.0
        - type: perfect_fluid
          links: [0.3333333333333333, 1.0, 0.3333333333333333]
          aspect_ratio: 0.2
          fluid_density: 1.0
          body_density: 1.0
          preset: perfect_fluid_eta_1_3
          eta: 0.3333333333333333
        - type: perfect_fluid
          links: [0.5, 1.0, 0.5]
          aspect_ratio: 0.2
          fluid_density: 1.0
          body_density: 1.0
          preset: perfect_fluid_eta_1_2
          eta: 0.5
        conventions: {joint_angles: 'phi1 = theta_middle - theta_rear, phi2 = theta_front - theta_middle', middle_frame: 'origin
            at the middle link''s centre; x axis along the middle link, pointing from the rear joint to the front joint',
          links: 'lengths are given [rear, middle, front]', connection: 'body velocity xi = (v_x, v_y, omega) = +A(phi)
            phidot (no minus sign; GeometricSystemPlotter''s local connection carries the opposite sign); rows of A are
            x, y, theta, columns phi1, phi2', orientation: 'counter-clockwise in the (phi1, phi2) plane is the positive
            gait direction; a small counter-clockwise circle moves Purcell''s swimmer toward -x', eta: eta = l_outer / l_middle
            (outer link length over middle link length), frames: 'a frame is beta(phi) in SE(2), the new frame''s pose in
            the middle frame (h = g beta); A'' = Ad(beta^-1) A + beta^-1 dbeta/dphi; com_mean is the length-weighted centroid
            of the link centres with the length-weighted mean link angle (not exactly the centre of mass for perfect-fluid
            links)', units: 'lengths in the caller''s unit, angles in radians'}
        tolerances: {note: no computation}
        version: models-2
    ConnectionAnswer:
      summary: The answer to the request example
      value:
        model:
          type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
        frame: middle
        tolerances: {method: exact, note: direct 3x3 solve; derivatives by Leibniz's rule and truncated Taylor arithmetic;
            exact up to double-precision rounding}
        version: connection-2
        A:
        - - [0.0, 0.0]
          - [-0.16666666666666666, -0.16666666666666666]
          - [0.2592592592592593, -0.2592592592592593]
        - - [-0.10388589164309171, -0.10388589164309171]
          - [-0.14262138683387218, -0.14262138683387218]
          - [0.26700330431167807, -0.26700330431167807]
    DisplacementAnswer:
      summary: The answer to the request example
      value:
        model:
          type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
        frame: middle
        gait:
          type: circle
          amplitude: 1.0
          center: [0.0, 0.0]
          direction: ccw
          phase: 0.7853981633974483
        methods: [exact, bvi, cbvi]
        tolerance: {rtol: 1.0e-11, atol: 1.0e-12, max_steps: 500000, rtol_floor: 1.0e-13, atol_floor: 1.0e-15}
        version: displacement-7
        exact: {x: -0.15384247295197784, y: 0.0, theta: 0.0}
        stats: {steps: 84, rhs_evals: 106, quarter_symmetry: true}
        bvi: {x: -0.4007940712533533, y: 4.85722573273506e-17, theta: 1.6653345369377348e-16}
        cbvi: {x: -0.15575432262833921, y: 3.837700762355788e-19, theta: 1.734723475976807e-17}
        cbvi_twist: {x: -0.15575432262833921, y: 1.734723475976807e-18, theta: 1.734723475976807e-17}
        error:
          bvi: {x: -0.24695159830137547, y: 4.85722573273506e-17, theta: 1.6653345369377348e-16}
          cbvi: {x: -0.0019118496763613768, y: 3.837700762355788e-19, theta: 1.734723475976807e-17}
    SweepAnswer:
      summary: The answer to the request example
      value:
        model:
          type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
        frame: middle
        family: circle
        direction: ccw
        center: [0.0, 0.0]
        amplitudes: {from: 0.5, to: 2.5, count: 5}
        methods: [exact]
        tolerance: {rtol: 1.0e-11, atol: 1.0e-12, max_steps: 500000, rtol_floor: 1.0e-13, atol_floor: 1.0e-15}
        phase: 0.7853981633974483
        version: sweep-5
        amplitude: [0.5, 1.0, 1.5, 2.0, 2.5]
        exact:
          x: [-0.045899908699915094, -0.15384247295197784, -0.24135414958482165, -0.19712749368203789, 0.03905330363686898]
          y: [0.0, 0.0, 0.0, 0.0, 0.0]
          theta: [0.0, 0.0, 0.0, 0.0, 0.0]
        zero_crossings: [2.4366640145901406]
        extrema:
        - {amplitude: 1.6331625060190373, x: -0.24685617943176277, kind: min}
    HeightFunctionsAnswer:
      summary: The answer to the request example
      value:
        model:
          type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
        frame: middle
        phi1: [-2.5, -1.25, 0.0, 1.25, 2.5]
        phi2: [-2.5, -1.25, 0.0, 1.25, 2.5]
        height:
          x:
          - [-0.045047724493171466, -0.041287671603671576, -0.008462421956067154, 0.00624495742364755, -0.05146042367996456]
          - [-0.041287671603671576, -0.1210694910102198, -0.02095437861849052, 0.06073588119722759, 0.00624495742364755]
          - [-0.008462421956067154, -0.02095437861849052, -0.06172839506172843, -0.02095437861849052, -0.008462421956067154]
          - [0.00624495742364755, 0.06073588119722759, -0.02095437861849052, -0.1210694910102198, -0.041287671603671576]
          - [-0.05146042367996456, 0.00624495742364755, -0.008462421956067154, -0.041287671603671576, -0.045047724493171466]
        tolerances:
          junction_abs: {x: 0.006053474550510991}
          junction_rel_default: 0.05
          vertex_edge_tol: 1.0e-13
          integral_rule: 'O(h^4): cubic rule on grid values inside, degree-5 rule on polygon-clipped cells'
        version: height-functions/2-minpert2
        zero_level:
          x:
            curves:
            - points:
              - [0.45533916448346395, -2.5]
              - [0.23834472395202283, -1.25]
              - [1.25, -0.23834472395202289]
              - [2.5, -0.4553391644834639]
              closed: false
              integral: null
            - points:
              - [1.6913101363545902, -2.5]
              - [2.5, -1.69131013635459]
              closed: false
              integral: null
            - points:
              - [-2.5, 0.45533916448346395]
              - [-1.25, 0.23834472395202283]
              - [-0.23834472395202289, 1.25]
              - [-0.4553391644834639, 2.5]
              closed: false
              integral: null
            - points:
              - [-1.69131013635459, 2.5]
              - [-2.5, 1.6913101363545902]
              closed: false
              integral: null
            junctions: []
    OptimalGaitAnswer:
      summary: The answer to the request example
      value:
        solutions:
        - phi1_0: 1.4117237138479237
          start: diagonal
          corner_lambda3_excess: null
          direction: cw
          displacement: {x: 0.31055031411948375, y: -2.387476800716645e-11, theta: -2.125277144401023e-11}
          displacement_quarter: {x: 0.3105967199997912, y: 0.0, theta: 0.0}
          quarter:
            path_length: 2.8157001554602585
            end: [0.7691699390034711, -0.7691699390035159]
            x: 0.0776491799999478
            y: 0.37189211349828893
            theta: 0.5648935527548055
          arcs:
          - kind: singular
            t_entry: 0.0
            t_exit: 2.8157001554602585
            entry: [1.4117237138479237, 1.4117237138479237]
            exit: [0.7691699390034711, -0.7691699390035159]
            tangent_min: 0.31490330002951966
            psi_max: 3.226705708181399e-11
          points:
          - [1.4117237138479237, 1.4117237138479237]
          - [1.8217392190424653, 0.8439332249354383]
          - [1.809418684609427, 0.17354569516094018]
          - [1.3030556748898134, -0.31111623451364934]
          - [0.7691699390034935, -0.7691699390034935]
          - [0.31111623451364934, -1.3030556748898134]
          - [-0.17354569516094018, -1.809418684609427]
          - [-0.8439332249354383, -1.8217392190424653]
          - [-1.4117237138479237, -1.4117237138479237]
          - [-1.8217392190424653, -0.8439332249354383]
          - [-1.809418684609427, -0.17354569516094018]
          - [-1.3030556748898134, 0.31111623451364934]
          - [-0.7691699390034935, 0.7691699390034935]
          - [-0.31111623451364934, 1.3030556748898134]
          - [0.17354569516094018, 1.809418684609427]
          - [0.8439332249354383, 1.8217392190424653]
          gait:
            type: polyline
            points:
            - [1.4117237138479237, 1.4117237138479237]
            - [1.8217392190424653, 0.8439332249354383]
            - [1.809418684609427, 0.17354569516094018]
            - [1.3030556748898134, -0.31111623451364934]
            - [0.7691699390034935, -0.7691699390034935]
            - [0.31111623451364934, -1.3030556748898134]
            - [-0.17354569516094018, -1.809418684609427]
            - [-0.8439332249354383, -1.8217392190424653]
            - [-1.4117237138479237, -1.4117237138479237]
            - [-1.8217392190424653, -0.8439332249354383]
            - [-1.809418684609427, -0.17354569516094018]
            - [-1.3030556748898134, 0.31111623451364934]
            - [-0.7691699390034935, 0.7691699390034935]
            - [-0.31111623451364934, 1.3030556748898134]
            - [0.17354569516094018, 1.809418684609427]
            - [0.8439332249354383, 1.8217392190424653]
            interpolation: spline
          path_length: 11.262800621841034
          best_circle:
            amplitude: 1.6331625060189583
            direction: cw
            displacement: {x: 0.2468561794317732, y: 0.0, theta: 0.0}
            at_amplitude_limit: false
            pmp_margin: 0.06369413468771054
          best_square:
            amplitude: 1.3906076693961087
            direction: cw
            displacement: {x: 0.23478247929452897, y: 0.0, theta: 0.0}
            at_amplitude_limit: false
            pmp_margin: 0.07576783482495478
          checks: {residual_lambda3_tf: -8.005748841632965e-16, lambda3_0: -0.37189211349828927, lambda1_plus_lambda2_at_start: 0.0,
            lambda1_minus_lambda2_at_end: -8.895648107021259e-12, end_at_corner: false, lambda3_minus_y_deviation: 4.996003610813204e-16,
            costate_consistency: 1.2694068018959115e-10, end_crossing_angle: 9.028031637431707e-15, nu_min: null, displacement_agreement: 4.6405880307465175e-05}
          local_optimality:
            checked: true
            passed: true
            max_dx: -4.788072638983731e-06
            tolerance: 5.2422012564779354e-09
            perturbations:
            - {mode: 0, eps: -0.01, dx: -0.000130003578543314}
            - {mode: 0, eps: 0.01, dx: -0.0001387186852678246}
            - {mode: 1, eps: -0.01, dx: -8.191790872047466e-05}
            - {mode: 1, eps: 0.01, dx: -0.00010031178027114507}
            - {mode: 2, eps: -0.01, dx: -5.007601621398461e-05}
            - {mode: 2, eps: 0.01, dx: -8.597613958916117e-05}
            - {mode: 3, eps: -0.01, dx: -4.788072638983731e-06}
            - {mode: 3, eps: 0.01, dx: -0.00010214756009857551}
            representation: polyline
            points: 16
            harmonics: 0
            x_unperturbed: 0.31055031411948375
            method: 'symmetric radial bumps phi (1 + eps cos(2 mode (psi - pi/4))), clipped to the bound, exact re-integration
              against the unperturbed loop in the same representation (fourier: the series of the gait''s vertices, smooth
              gaits; resampled_spline: 256 vertices; half_loop: linear gaits, the half closed by the diagonal chord, which
              moves by exactly x/2); passed when no dx exceeds tolerance'
        failures:
        - kind: start_singular
          direction: null
          phi1_0: [2.16, 3.1900000000000004]
          location: [3.141592653589793, 3.141592653589793]
          value: 0.0
          message: 'the rotational curvature D_theta vanishes on the diagonal at phi1(0) = 3.14159265: lambda3(0) = Psi/D_theta
            has a pole there and the residual changes sign through infinity (no extremal starts there)'
          closest_approach: null
        - kind: nu_negative
          direction: cw
          phi1_0: [2.16, 2.16]
          location: [3.2, -1.5491605901178167]
          value: 0.19534156296971664
          message: 'maximising x clockwise: for phi1(0) in [2.1600, 2.1600] (1 of the scanned starts) no extremal: at the
            entry to phi1 = +3.2 the multiplier nu would be negative: the singular arc crosses the bound; closest approach
            to A = B = 0: sqrt(A^2+B^2) = 0.2 of its arc maximum at (2.4417, 1.6738)'
          closest_approach:
            phi: [2.4417480977512716, 1.6737799559818394]
            tangent_ratio: 0.19534156296971664
        - kind: exit_outward
          direction: cw
          phi1_0: [3.1900000000000004, 3.1900000000000004]
          location: [3.2, -0.11913474007575786]
          value: 0.9998578309317591
          message: 'maximising x clockwise: for phi1(0) in [3.1900, 3.1900] (1 of the scanned starts) no extremal: leaving
            the bound phi1 = +3.2 at (3.200000, -0.119135) the singular direction reverses the motion of phi2; closest approach
            to A = B = 0: sqrt(A^2+B^2) = 1 of its arc maximum at (3.2000, 3.1800)'
          closest_approach:
            phi: [3.2, 3.180009434677161]
            tangent_ratio: 0.9998578309317591
        - kind: exit_outward
          direction: cw
          phi1_0: [3.2, 3.2]
          location: [3.2, -0.18514965734491196]
          value: 6.814260041129374
          message: 'maximising x clockwise: corner start at (b, b), lambda3(0) excess in [0.426, 6.81] (4 samples): leaving
            the bound phi1 = +3.2 at (3.200000, -0.185150) the singular direction reverses the motion of phi2'
          closest_approach: null
        - kind: no_sign_change
          direction: cw
          phi1_0: [0.1, 3.1900000000000004]
          location: null
          value: 0.24222178187372345
          message: 'maximising x clockwise: the shooting residual lambda3(t_f) does not change sign between scanned starts
            that reach the anti-diagonal (smallest |lambda3(t_f)| = 0.242 at phi1(0) = 1.1300)'
          closest_approach: null
        - kind: nu_negative
          direction: ccw
          phi1_0: [3.1900000000000004, 3.1900000000000004]
          location: [3.2, 3.179933913855811]
          value: 0.9998578309317591
          message: 'maximising x counter-clockwise: for phi1(0) in [3.1900, 3.1900] (1 of the scanned starts) no extremal:
            on the bound phi1 = +3.2 the multiplier nu = -8.75e-05 < 0; closest approach to A = B = 0: sqrt(A^2+B^2) = 1
            of its arc maximum at (3.2000, 3.1800)'
          closest_approach:
            phi: [3.2, 3.180009434677161]
            tangent_ratio: 0.9998578309317591
        - kind: exit_outward
          direction: ccw
          phi1_0: [3.2, 3.2]
          location: [3.2, 3.1769845581433005]
          value: 6.814260041129374
          message: 'maximising x counter-clockwise: corner start at (b, b), lambda3(0) excess in [0.426, 6.81] (4 samples):
            leaving the bound phi1 = +3.2 at (3.200000, 3.176985) the singular direction reverses the motion of phi2'
          closest_approach: null
        scan:
        - {phi1_0: 0.1, lambda3_0: -8.318520994293024, residual: -8.286571284889694, outcome: ok, direction: cw}
        - {phi1_0: 1.1300000000000001, lambda3_0: -0.5660231819867239, residual: -0.24222178187372345, outcome: ok, direction: cw}
        - {phi1_0: 2.16, lambda3_0: -0.08501417386258105, residual: null, outcome: nu_negative, direction: cw}
        - {phi1_0: 3.1900000000000004, lambda3_0: 2.0587126502472315, residual: null, outcome: exit_outward, direction: cw}
        - {phi1_0: 0.1, lambda3_0: -8.318520994293024, residual: -8.286571284889694, outcome: ok, direction: ccw}
        - {phi1_0: 1.1300000000000001, lambda3_0: -0.5660231819867239, residual: -0.24222178187372345, outcome: ok, direction: ccw}
        - {phi1_0: 2.16, lambda3_0: -0.08501417386258105, residual: 0.27526524499563265, outcome: ok, direction: ccw}
        - {phi1_0: 3.1900000000000004, lambda3_0: 2.0587126502472315, residual: null, outcome: nu_negative, direction: ccw}
        model:
          type: purcell
          links: [1.0, 1.0, 1.0]
          drag_coefficient: 1.0
          drag_ratio: 2.0
          preset: purcell
        frame: minimum_perturbation
        displacement_frame: middle
        bound: 3.2
        search:
          phi1_0: [0.1, 3.1900000000000004]
          samples: 4
        tolerance: {rtol: 1.0e-10, atol: 1.0e-12, phi1_0: 1.0e-10, displacement_rtol: 1.0e-11, displacement_atol: 1.0e-12,
          scan_rtol: 1.0e-06, tangent_ratio: 0.0001, max_angle: 6.5}
        points: 16
        compare_zero_level: false
        quarters_integrated: 24
        version: optimal-gait-7
