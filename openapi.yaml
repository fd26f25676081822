openapi: 3.1.0
info:
  title: mammasim
  version: 0.1.0
  description: >
    Nonlinear finite-element simulation of the breast. Units: mm, kPa, kg/m^3, m/s^2, s.
    Errors are application/problem+json (RFC 9457) with the JSON pointer of the offending
    field in `pointer`, the framework's own rejections included (a query string that does
    not parse: 400; a method a route does not take: 405; a body over the limit: 413; a job
    body that is not JSON: 415). With API keys configured every /v1 call needs
    `Authorization: Bearer <key>` (401 without). A store that cannot be written answers 503,
    one out of space 507, both with Retry-After; a 202 means the job is committed.
paths:
  /healthz:
    get:
      summary: Liveness (answers while draining, until the listener closes)
      responses:
        "200": {description: ok, content: {text/plain: {}}}
  /readyz:
    get:
      summary: Readiness (not draining; the store reads, commits a write and has its free-space reserve)
      responses:
        "200": {description: ready, content: {text/plain: {}}}
        "503": {$ref: "#/components/responses/Problem"}
  /metrics:
    get:
      summary: Prometheus text (jobs by state, queue depth, solve seconds)
      responses:
        "200": {description: Prometheus exposition format, content: {text/plain: {}}}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/meshes:
    post:
      summary: Upload a volume mesh
      parameters:
        - {name: format, in: query, schema: {enum: [json, msh, vtu, vtk, inp]}, description: "default: from Content-Type (application/x-gmsh, model/vtu), else json"}
        - {name: name, in: query, schema: {type: string}}
      requestBody:
        required: true
        content:
          application/json: {}
          application/octet-stream: {}
      responses:
        "201":
          description: stored; Location names it
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/MeshSummary"}}}
          links:
            summary: {operationId: getMesh, parameters: {id: "$response.body#/id"}}
        "400": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
    get:
      summary: The tenant's meshes (summaries), newest first
      responses:
        "200":
          description: the summaries
          content:
            application/json:
              schema:
                type: object
                required: [meshes]
                additionalProperties: false
                properties:
                  meshes: {type: array, items: {$ref: "#/components/schemas/MeshSummary"}}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/meshes/{id}:
    get:
      operationId: getMesh
      summary: Summary of an uploaded mesh
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: summary, content: {application/json: {schema: {$ref: "#/components/schemas/MeshSummary"}}}}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/traces:
    post:
      summary: Upload motion capture (.trc or CSV with time and <marker>_x/_y/_z columns)
      parameters:
        - {name: format, in: query, schema: {enum: [trc, csv], default: trc}}
        - {name: name, in: query, schema: {type: string}}
      requestBody: {required: true, content: {text/plain: {}}}
      responses:
        "201":
          description: stored; Location names it
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/TraceSummary"}}}
          links:
            summary: {operationId: getTrace, parameters: {id: "$response.body#/id"}}
        "400": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
    get:
      summary: The tenant's traces (summaries)
      responses:
        "200":
          description: the summaries
          content:
            application/json:
              schema:
                type: object
                required: [traces]
                additionalProperties: false
                properties:
                  traces: {type: array, items: {$ref: "#/components/schemas/TraceSummary"}}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/traces/{id}:
    get:
      operationId: getTrace
      summary: Summary of an uploaded trace
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: summary, content: {application/json: {schema: {$ref: "#/components/schemas/TraceSummary"}}}}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs:
    post:
      summary: Submit an experiment definition
      parameters:
        - {name: Idempotency-Key, in: header, schema: {type: string}}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/JobSpec"}
            examples:
              posture:
                summary: the built-in breast on a slab under gravity, one load step (about a second)
                value:
                  kind: static
                  mesh: breast_on_slab
                  element: tet4
                  materials:
                    breast: {model: neo_hookean, c10_kpa: 0.54, nu: 0.495}
                    chestwall: {model: neo_hookean, c10_kpa: 5.0, nu: 0.495}
                  gravity_m_s2: [0, -9.81, 0]
                  fixed: [posterior]
                  landmarks: [nipple]
                  steps: 1
      responses:
        "202":
          description: committed to the store and queued; Location names the job
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
          links:
            status: {operationId: getJob, parameters: {id: "$response.body#/id"}}
            result: {operationId: getJobResult, parameters: {id: "$response.body#/id"}}
            cancel: {operationId: cancelJob, parameters: {id: "$response.body#/id"}}
            mesh: {operationId: getJobMesh, parameters: {id: "$response.body#/id"}}
            residual: {operationId: getJobCurve, parameters: {id: "$response.body#/id", name: residual}}
        "200":
          description: the job first submitted with this Idempotency-Key and body
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "413": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
    get:
      summary: List jobs, newest first
      parameters:
        - {name: status, in: query, schema: {enum: [queued, running, succeeded, failed, cancelled]}}
        - {name: page_size, in: query, schema: {type: integer, minimum: 1, maximum: 500, default: 50}}
        - {name: page_token, in: query, schema: {type: string}}
      responses:
        "200":
          description: one page
          content:
            application/json:
              schema:
                type: object
                required: [jobs, next_page_token]
                additionalProperties: false
                properties:
                  jobs: {type: array, items: {$ref: "#/components/schemas/Job"}}
                  next_page_token: {type: [string, "null"]}
        "400": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}:
    get:
      operationId: getJob
      summary: Status, progress, timings, error
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}, description: the job}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/cancel:
    post:
      operationId: cancelJob
      summary: Cancel (queued at once; running between Newton iterations)
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "202": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/result:
    get:
      operationId: getJobResult
      summary: The result document of a succeeded job
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200":
          description: "result (static: status, landmarks, max_displacement_mm, newton_iterations, wall_s, log; dynamic: motion, times_s, theta_deg, nipple_distance_mm, dl_fem_pct, nipples or walking; calibrate: experiment, gssm_steps, static_evaluations, refinement, best_alpha, best_materials, timings, warnings; compression: lesion_model, lesion (centroids, travel, volume, area), lesion_elements, total_elements, centroid_error, overlap, target_fit, reference (rms_mm, max_mm, max_node, rms_axis_mm, mean_offset_mm: nodal distance to a peer solver's compressed mesh given as spec.reference.mesh), budget_minutes, estimate, solve; bra_fit: fits, comparison, motion)"
          content: {application/json: {schema: {type: object}}}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/events:
    get:
      operationId: getJobEvents
      summary: Server-sent events (progress with step, iteration, residual, percent, eta_s; then finished)
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: "events `progress` and `finished`, data as JSON", content: {text/event-stream: {}}}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/mesh:
    get:
      operationId: getJobMesh
      summary: Deformed mesh of a job (displacement, pressure; region, J, stresses, energy), or its deformed skin as STL; the artifacts `mammasim run` writes
      parameters:
        - {$ref: "#/components/parameters/id"}
        - {name: format, in: query, schema: {enum: [vtu, json, stl], default: vtu}}
        - {name: frame, in: query, schema: {type: integer, minimum: 0, default: 0}}
        - {name: part, in: query, description: "breast; the lesion of a compression job (vtu: lesion mesh with displacement; json: deformed surface; stl); partial: the state a compression stopped by its budget reached (vtu, json); bra: a bra fit's fabric with strain and membrane force per triangle (vtu, stl); skin: a bra fit's skin with the contact pressure per node and face (vtu); wires: a bra fit's under-wires and gore with axial force and bending moment per beam (vtu)", schema: {enum: [breast, lesion, partial, bra, skin, wires], default: breast}}
      responses:
        "200":
          description: the mesh
          content:
            model/vtu+xml: {}
            application/json: {schema: {type: object}}
            model/stl: {}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/curves/{name}:
    get:
      operationId: getJobCurve
      summary: A named curve of the result, one of its `curves` (static, compression - residual; dynamic - nipple_distance or walking; calibrate - rmse, dl_curves, trajectories), JSON columns or CSV
      parameters:
        - {$ref: "#/components/parameters/id"}
        - {name: name, in: path, required: true, schema: {type: string}}
        - {name: format, in: query, schema: {enum: [json, csv], default: json}}
      responses:
        "200":
          description: "columns as JSON arrays, or CSV"
          content:
            application/json: {schema: {type: object, additionalProperties: {type: array}}}
            text/csv: {}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
components:
  parameters:
    id: {name: id, in: path, required: true, schema: {type: string}}
  responses:
    Problem:
      description: RFC 9457 problem (a 503 or 507 carries Retry-After)
      headers: {Retry-After: {schema: {type: integer}}}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
  schemas:
    Problem:
      type: object
      required: [type, title, status, detail]
      additionalProperties: false
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer, minimum: 400, maximum: 599}
        detail: {type: string, maxLength: 2000}
        pointer: {type: string, description: JSON pointer of the field (a body's, or /query/<name>, /headers/<name>, /path)}
    Job:
      type: object
      required: [id, kind, status, priority, attempts, max_attempts, cancel_requested, progress, error, plan, created_at_ms, started_at_ms, finished_at_ms]
      additionalProperties: false
      properties:
        id: {type: string}
        kind: {enum: [static, dynamic, calibrate, compression, bra_fit]}
        status: {enum: [queued, running, succeeded, failed, cancelled]}
        priority: {type: integer}
        attempts: {type: integer, minimum: 0}
        max_attempts: {type: integer, minimum: 1}
        cancel_requested: {type: boolean}
        progress:
          description: the last progress heartbeat (null before the first)
          type: [object, "null"]
          properties:
            event: {const: progress}
            step: {type: integer}
            iteration: {type: integer}
            t: {type: number}
            residual: {type: number}
            percent: {type: number, minimum: 0, maximum: 100}
            eta_s: {type: [number, "null"]}
        error:
          description: why the job failed (null unless failed)
          type: [object, "null"]
          required: [title, detail]
          properties:
            title: {type: string}
            detail: {type: string}
            pointer: {type: [string, "null"]}
        plan:
          description: what compiling the spec at submission found
          type: [object, "null"]
          required: [kind, nodes, tets, equations, estimate_minutes, warnings]
          additionalProperties: false
          properties:
            kind: {type: string}
            nodes: {type: integer}
            tets: {type: integer}
            equations: {type: integer}
            estimate_minutes: {type: [number, "null"]}
            warnings: {type: array, items: {type: string}}
        created_at_ms: {type: integer}
        started_at_ms: {type: [integer, "null"]}
        finished_at_ms: {type: [integer, "null"]}
    MeshSummary:
      type: object
      required: [id, nodes, tets, regions, node_sets, source_format]
      properties:
        id: {type: string}
        name: {type: [string, "null"]}
        source_format: {enum: [json, msh, vtu, vtk, inp]}
        nodes: {type: integer}
        tets: {type: integer}
        regions: {type: array, items: {type: object, required: [name], properties: {name: {type: string}, tets: {type: integer}, volume_ml: {type: number}}}}
        node_sets: {type: [array, object]}
        facet_sets: {type: [array, object]}
        landmarks: {type: [array, object]}
        quality: {type: object}
        warnings: {type: array, items: {type: string}}
    TraceSummary:
      type: object
      required: [id, markers, rate_hz, frames, duration_s, gaps]
      properties:
        id: {type: string}
        name: {type: [string, "null"]}
        source_format: {enum: [trc, csv]}
        markers: {type: array, items: {type: string}}
        rate_hz: {type: number}
        frames: {type: integer}
        duration_s: {type: number}
        gaps: {type: array, items: {type: object}}
    # --- generated from the Rust spec types: MAMMASIM_BLESS=1 cargo test --test docs; do not edit below ---
    AngleGrid:
      description: |-
        The lean-angle sample grid of §3.3: from the initial upright angle (1.87°) to the end
        position (45°) in steps of 0.1°, 432 points (the last is 44.97°, since 45 − 1.87 is not
        a multiple of 0.1).
      properties:
        from_deg:
          format: double
          type: number
        step_deg:
          format: double
          type: number
        to_deg:
          format: double
          type: number
      required:
      - from_deg
      - to_deg
      - step_deg
      type: object
    Axis:
      enum:
      - x
      - y
      - z
      type: string
    BackLandmarks:
      additionalProperties: false
      properties:
        lpsis:
          type: string
        rpsis:
          type: string
        t7:
          type: string
      required:
      - lpsis
      - rpsis
      - t7
      type: object
    BraContactSpec:
      additionalProperties: false
      description: |-
        Skin–bra contact: penalty at points over the skin's facets, frictionless unless a Coulomb
        coefficient is given.
      properties:
        augmentation_tol_mm:
          default: 0.0
          description: |-
            Augmented Lagrangian at full load: re-solved until no skin point sinks deeper into the
            bra than this, mm (0: penalty only).
          format: double
          type: number
        friction:
          default: 0.0
          description: 'Coulomb friction coefficient between skin and fabric (0: frictionless).'
          format: double
          type: number
        penalty_kpa_per_mm:
          default: 10.0
          description: Contact pressure per mm of penetration, kPa/mm.
          format: double
          type: number
        search_radius_mm:
          default: 25.0
          description: How far skin and bra may slide along each other, mm.
          format: double
          type: number
        two_pass:
          default: false
          description: Also keep the bra's nodes out of the skin (two-pass contact).
          type: boolean
      type: object
    BraFabricsSpec:
      additionalProperties: false
      description: 'The fabric of each kind of component (default: seed 001''s Table 1).'
      properties:
        band:
          $ref: '#/components/schemas/FabricSpec'
          default:
            poisson: 0.34
            thickness_mm: 0.75
            young_kpa: 1318.0
        cup:
          $ref: '#/components/schemas/FabricSpec'
          default:
            poisson: 0.32
            thickness_mm: 1.05
            young_kpa: 3500.0
        strap:
          $ref: '#/components/schemas/FabricSpec'
          default:
            poisson: 0.34
            thickness_mm: 0.75
            young_kpa: 1318.0
      type: object
    BraMotionSpec:
      additionalProperties: false
      description: The `motion` section of a bra fit.
      properties:
        dynamics:
          $ref: '#/components/schemas/DynamicsSettings'
          default:
            beta: 0.25
            damping_band_hz:
            - 1.0
            - 10.0
            damping_ratio: 0.2
            drive_knot_s: 0.1
            dt_s: 0.02
            gamma: 0.5
            residual_tol: 1e-6
        filter_window:
          default: 5
          description: 'Frames of the centred moving average on the recorded tracks (1: none).'
          format: uint
          minimum: 0
          type: integer
        walking:
          $ref: '#/components/schemas/WalkingSpec'
          description: |-
            The drive: a trace with the clavicle marker (and the right nipple's, for the
            comparison with the measured motion).
      required:
      - walking
      type: object
    BraSpec:
      additionalProperties: false
      description: |-
        The bra: the parametric design's style (or a designer's surface), its fabrics and the
        pre-tension.
      properties:
        anchors:
          additionalProperties:
            items:
              items:
                format: double
                type: number
              maxItems: 3
              minItems: 3
              type: array
            type: array
          default: {}
          description: |-
            Held points of each component (hook ends, shoulder points), mm: each the component's
            node nearest to it.
          type: object
        bending:
          default: true
          description: 'Discrete-shell bending in the fabric (off: membranes only).'
          type: boolean
        components:
          additionalProperties:
            $ref: '#/components/schemas/ComponentKindSpec'
          default: {}
          description: |-
            The kind of each group of `surface`: `band`, `cup` or `strap` (its fabric and
            pre-tension follow).
          type: object
        fabrics:
          $ref: '#/components/schemas/BraFabricsSpec'
          default:
            band:
              poisson: 0.34
              thickness_mm: 0.75
              young_kpa: 1318.0
            cup:
              poisson: 0.32
              thickness_mm: 1.05
              young_kpa: 3500.0
            strap:
              poisson: 0.34
              thickness_mm: 0.75
              young_kpa: 1318.0
        pre_tension:
          default: 0.2
          description: 'Initial strain of band and straps, along their length (seed 001: 0.2), 0..=0.5.'
          format: double
          type: number
        style:
          $ref: '#/components/schemas/BraStyleSpec'
          default:
            band_height_mm: 40.0
            coverage: 0.6
            cup_margin: 0.1
            edge_mm: 12.0
            offset_mm: 2.0
            strap_angle_deg: 10.0
            strap_width_mm: 18.0
            wire: false
        surface:
          anyOf:
          - $ref: '#/components/schemas/GroupedSurfaceSource'
          - type: 'null'
          default: null
          description: |-
            A designer's bra instead of the parametric one: a surface with a group per component
            (`{"file": "bra.obj"}` on the command line, or inline `vertices`, `triangles` and a
            group name per triangle), drawn on the subject as it is meshed, normals into the body.
      type: object
    BraStyleSpec:
      additionalProperties: false
      description: The parametric bra's style ([`BraStyle`]; each field defaults to its default).
      properties:
        band_height_mm:
          default: 40.0
          description: Band height, mm (15..=80).
          format: double
          type: number
        coverage:
          default: 0.6
          description: Fraction of the cup disk's height the cup covers from its bottom (0.3..=0.9).
          format: double
          type: number
        cup_margin:
          default: 0.1
          description: How far the cup extends past the breast's base rim, fraction of its radius (0..=0.3).
          format: double
          type: number
        edge_mm:
          default: 12.0
          description: Fabric lattice edge length, mm (3..=30).
          format: double
          type: number
        offset_mm:
          default: 2.0
          description: Distance the bra starts outside the skin, mm (0..=10).
          format: double
          type: number
        strap_angle_deg:
          default: 10.0
          description: Outward lean of the straps from vertical, degrees (-30..=30).
          format: double
          type: number
        strap_width_mm:
          default: 18.0
          description: Strap width, mm (8..=40).
          format: double
          type: number
        wire:
          default: false
          description: |-
            Under-wires along the cups' lower seams and the gore between them (seed 001: steel,
            3 mm, 200 GPa).
          type: boolean
      type: object
    BraSubjectSpec:
      additionalProperties: false
      description: The standing subject.
      properties:
        element:
          $ref: '#/components/schemas/ElementChoice'
          default: default
        materials:
          additionalProperties:
            $ref: '#/components/schemas/MaterialSpec'
          description: Materials keyed by region name.
          type: object
        mesh:
          $ref: '#/components/schemas/MeshSource'
        skin:
          anyOf:
          - $ref: '#/components/schemas/SkinSpec'
          - type: 'null'
          default: null
          description: |-
            A skin membrane over a surface of the mesh (default surface `skin`, the one the bra
            touches), as in a `static` job.
      required:
      - mesh
      - materials
      type: object
    CalibrationSettings:
      additionalProperties: false
      properties:
        angle_grid:
          $ref: '#/components/schemas/AngleGrid'
          default:
            from_deg: 1.87
            step_deg: 0.1
            to_deg: 45.0
          description: |-
            Angle grid of the RMSE (paper: 1.87–45 degrees by 0.1, 432 points); clipped to the
            range the trace covers.
        dynamics:
          $ref: '#/components/schemas/DynamicsSettings'
          default:
            beta: 0.25
            damping_band_hz:
            - 1.0
            - 10.0
            damping_ratio: 0.2
            drive_knot_s: 0.1
            dt_s: 0.02
            gamma: 0.5
            residual_tol: 1e-6
        epsilon:
          default: 2.0
          description: 'Stop the static search when `|b - a| <= epsilon` (paper: 2).'
          format: double
          type: number
        exclude_below_fraction:
          default: 0.1
          description: |-
            Grid points with |dL_exp| below this fraction of its largest magnitude are left out
            of the relative RMSE (the relative error is undefined where dL_exp is near zero, at
            the start of the lean).
          format: double
          type: number
        filter_window:
          default: 5
          description: 'Moving-average window M of Eq. 18 (paper: 5).'
          format: uint
          minimum: 0
          type: integer
        interval:
          default:
          - 1.0
          - 30.0
          description: 'Initial interval of alpha (paper: [1, 30]).'
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
        method:
          $ref: '#/components/schemas/SearchMethod'
          default: golden_section
        objective:
          $ref: '#/components/schemas/Objective'
          default: nipple_distance
          description: What the fixed-step stage minimises.
        parallel:
          default: 1
          description: Evaluations of one stage run concurrently (threads), at most this many.
          format: uint
          minimum: 0
          type: integer
        ratio:
          default: 0.618
          format: double
          type: number
        refinement_interval:
          default: null
          description: 'Refinement interval; default: the static bracket rounded outward to the step.'
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type:
          - array
          - 'null'
        refinement_step:
          default: 0.25
          description: 'Fixed step of the dynamic refinement (paper: 0.25).'
          format: double
          type: number
        static_only:
          default: false
          description: Skip the dynamic stage (static calibration only).
          type: boolean
        uncertainty:
          $ref: '#/components/schemas/UncertaintySettings'
          default:
            confidence: 0.95
            draws: 200
            drive_draws: 4
            seed: 1
          description: Bootstrap of the confidence interval of alpha.
        unload:
          $ref: '#/components/schemas/UnloadOptions'
          default:
            max_iterations: 40
            method: exact
            tolerance_mm: 0.01
      type: object
    ComponentKindSpec:
      description: What a component of an uploaded bra is.
      enum:
      - band
      - cup
      - strap
      type: string
    DynamicsSettings:
      additionalProperties: false
      description: Time integration and damping of the dynamic model.
      properties:
        beta:
          default: 0.25
          description: 'Newmark parameters (default: average acceleration, no numerical dissipation).'
          format: double
          type: number
        damping_band_hz:
          default:
          - 1.0
          - 10.0
          description: The two frequencies (Hz) at which the damping ratio is matched.
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
        damping_ratio:
          default: 0.2
          description: Damping ratio of the Rayleigh damping (Cai et al. 2018 measured 0.1–0.4 in vivo).
          format: double
          type: number
        drive_knot_s:
          default: 0.1
          description: |-
            Knot spacing (s) of the spline through the measured drive (lean angle, clavicle):
            the filtered samples are averaged over each knot interval, so that marker noise does
            not reach the torso acceleration (a second derivative) amplified by 1/dt^2.
          format: double
          type: number
        dt_s:
          default: 0.02
          description: Time step, s.
          format: double
          type: number
        gamma:
          default: 0.5
          format: double
          type: number
        residual_tol:
          default: 1e-6
          description: |-
            Newton tolerance: force residual relative to the weight (1e-6 moves a nipple by
            less than 1e-4 mm).
          format: double
          type: number
      type: object
    ElementChoice:
      oneOf:
      - enum:
        - mini
        - tet4
        - tet10
        type: string
      - const: default
        description: 'The locking-free default for tissue: the Herrmann/MINI mixed tet.'
        type: string
    FabricSpec:
      additionalProperties: false
      description: |-
        One fabric: thickness, Young's modulus and Poisson's ratio (a St. Venant–Kirchhoff
        membrane).
      properties:
        poisson:
          format: double
          type: number
        thickness_mm:
          format: double
          type: number
        young_kpa:
          format: double
          type: number
      required:
      - thickness_mm
      - young_kpa
      - poisson
      type: object
    FixedSpec:
      anyOf:
      - type: string
      - properties:
          components:
            items:
              $ref: '#/components/schemas/Axis'
            type: array
          set:
            type: string
        required:
        - set
        - components
        type: object
      - description: Nodes by index (0-based), e.g. the minimal supports that remove rigid-body modes.
        properties:
          components:
            items:
              $ref: '#/components/schemas/Axis'
            type: array
          name:
            type: string
          nodes:
            items:
              format: uint
              minimum: 0
              type: integer
            type: array
        required:
        - name
        - nodes
        - components
        type: object
      - description: |-
          `{"mass_centre": ["x"]}`: hold the body's mass centre in place along these axes, the
          translation that nothing but inertia holds in the dynamic problem (a breast fixed
          only in z at the chest wall between plates normal to y slides freely in x). One node
          is pinned during the solve and the converged body translated back; valid only when
          nothing else acts along the axis (checked). See [`mammasim_fe::mass_centre`].
        properties:
          mass_centre:
            items:
              $ref: '#/components/schemas/Axis'
            type: array
        required:
        - mass_centre
        type: object
    GroupedSurfaceSource:
      anyOf:
      - properties:
          file:
            type: string
        required:
        - file
        type: object
      - properties:
          groups:
            description: Group of each triangle, by name.
            items:
              type: string
            type: array
          triangles:
            items:
              items:
                format: uint
                minimum: 0
                type: integer
              maxItems: 3
              minItems: 3
              type: array
            type: array
          vertices:
            items:
              items:
                format: double
                type: number
              maxItems: 3
              minItems: 3
              type: array
            type: array
        required:
        - vertices
        - triangles
        - groups
        type: object
      description: |-
        A surface whose triangles are grouped (a designer's bra, a group per component): an OBJ
        file with `g` groups (command line only), or inline with a group name per triangle.
    InlineTrace:
      additionalProperties: false
      properties:
        markers:
          additionalProperties:
            items:
              items:
                format: double
                type: number
              maxItems: 3
              minItems: 3
              type:
              - array
              - 'null'
            type: array
          type: object
        times_s:
          items:
            format: double
            type: number
          type: array
      required:
      - times_s
      - markers
      type: object
    JobSpec:
      description: A job, tagged by `"kind"`.
      oneOf:
      - additionalProperties: false
        properties:
          element:
            $ref: '#/components/schemas/ElementChoice'
            default: default
          fixed:
            default: []
            description: 'Fixed node sets: a set name (all components) or `{"set", "components"}`.'
            items:
              $ref: '#/components/schemas/FixedSpec'
            type: array
          gravity_m_s2:
            default:
            - 0.0
            - 0.0
            - 0.0
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          kind:
            const: static
            type: string
          landmarks:
            default: []
            description: 'Landmarks to report: one-node sets or named points of the mesh.'
            items:
              type: string
            type: array
          materials:
            additionalProperties:
              $ref: '#/components/schemas/MaterialSpec'
            description: Materials keyed by region name.
            type: object
          mesh:
            $ref: '#/components/schemas/MeshSource'
          plates:
            default: []
            description: Frictionless rigid plates (compression paddles) acting on node sets.
            items:
              $ref: '#/components/schemas/PlateSpec'
            type: array
          prescribed:
            default: []
            items:
              $ref: '#/components/schemas/PrescribedSpec'
            type: array
          pressures:
            default: []
            items:
              $ref: '#/components/schemas/SurfaceLoadSpec'
            type: array
          skin:
            anyOf:
            - $ref: '#/components/schemas/SkinSpec'
            - type: 'null'
            default: null
            description: |-
              A skin membrane over a surface of the mesh (seed 001 puts the skin over the breast as
              shells; seed 003 as a thin layer): in-plane stiffness only, tied to the surface nodes.
          solver:
            $ref: '#/components/schemas/SolverSpec'
            default:
              divergence_ratio: 100000000.0
              energy_tol: 1e-6
              line_search: true
              max_increment: null
              max_iterations: 20
              min_increment: 0.0001
              predictor: true
              residual_tol: 1e-8
              stabilization: null
              tangent: auto
          steps:
            default: 10
            format: uint
            minimum: 0
            type: integer
          tractions:
            default: []
            items:
              $ref: '#/components/schemas/TractionSpec'
            type: array
        required:
        - kind
        - mesh
        - materials
        type: object
      - additionalProperties: false
        properties:
          alpha:
            default: 1.0
            description: Compensation factor (coefficients of the scaled regions = initial / alpha).
            format: double
            type: number
          dynamics:
            $ref: '#/components/schemas/DynamicsSettings'
            default:
              beta: 0.25
              damping_band_hz:
              - 1.0
              - 10.0
              damping_ratio: 0.2
              drive_knot_s: 0.1
              dt_s: 0.02
              gamma: 0.5
              residual_tol: 1e-6
          filter_window:
            default: 5
            format: uint
            minimum: 0
            type: integer
          kind:
            const: dynamic
            type: string
          motion:
            $ref: '#/components/schemas/MotionSpec'
          subject:
            $ref: '#/components/schemas/SubjectSpec'
          unload:
            $ref: '#/components/schemas/UnloadOptions'
            default:
              max_iterations: 40
              method: exact
              tolerance_mm: 0.01
        required:
        - kind
        - subject
        - motion
        type: object
      - additionalProperties: false
        properties:
          kind:
            const: calibrate
            type: string
          markers:
            $ref: '#/components/schemas/MarkerMap'
            default:
              LPSIS: LPSIS
              RPSIS: RPSIS
              T7: T7
              clavicle: clavicle
              nipple_left: nipple_left
              nipple_right: nipple_right
          settings:
            $ref: '#/components/schemas/CalibrationSettings'
            default:
              angle_grid:
                from_deg: 1.87
                step_deg: 0.1
                to_deg: 45.0
              dynamics:
                beta: 0.25
                damping_band_hz:
                - 1.0
                - 10.0
                damping_ratio: 0.2
                drive_knot_s: 0.1
                dt_s: 0.02
                gamma: 0.5
                residual_tol: 1e-6
              epsilon: 2.0
              exclude_below_fraction: 0.1
              filter_window: 5
              interval:
              - 1.0
              - 30.0
              method: golden_section
              objective: nipple_distance
              parallel: 1
              ratio: 0.618
              refinement_interval: null
              refinement_step: 0.25
              static_only: false
              uncertainty:
                confidence: 0.95
                draws: 200
                drive_draws: 4
                seed: 1
              unload:
                max_iterations: 40
                method: exact
                tolerance_mm: 0.01
          subject:
            $ref: '#/components/schemas/SubjectSpec'
          trace:
            $ref: '#/components/schemas/TraceSource'
          walking:
            anyOf:
            - $ref: '#/components/schemas/WalkingSpec'
            - type: 'null'
            default: null
            description: Optionally, a walking trace predicted with the calibrated material (Table 4).
        required:
        - kind
        - subject
        - trace
        type: object
      - additionalProperties: false
        properties:
          breast:
            $ref: '#/components/schemas/StaticSpec'
          budget_minutes:
            default: 30.0
            description: 'Wall-clock budget of the solve, minutes (seed 002: a clinical planner''s 30).'
            format: double
            type: number
          kind:
            const: compression
            type: string
          lesion:
            $ref: '#/components/schemas/LesionSpec'
          observed:
            anyOf:
            - $ref: '#/components/schemas/ObservedLesion'
            - type: 'null'
            default: null
          reference:
            anyOf:
            - $ref: '#/components/schemas/ReferenceSpec'
            - type: 'null'
            default: null
            description: |-
              Another answer for the same breast mesh, node for node (a peer solver's compressed
              mesh, e.g. NiftySim's): the report gives the RMS and largest nodal distance to it.
          target_surface:
            anyOf:
            - $ref: '#/components/schemas/TargetSurfaceSpec'
            - type: 'null'
            default: null
        required:
        - kind
        - breast
        - lesion
        type: object
      - additionalProperties: false
        properties:
          bra:
            $ref: '#/components/schemas/BraSpec'
            default:
              anchors: {}
              bending: true
              components: {}
              fabrics:
                band:
                  poisson: 0.34
                  thickness_mm: 0.75
                  young_kpa: 1318.0
                cup:
                  poisson: 0.32
                  thickness_mm: 1.05
                  young_kpa: 3500.0
                strap:
                  poisson: 0.34
                  thickness_mm: 0.75
                  young_kpa: 1318.0
              pre_tension: 0.2
              style:
                band_height_mm: 40.0
                coverage: 0.6
                cup_margin: 0.1
                edge_mm: 12.0
                offset_mm: 2.0
                strap_angle_deg: 10.0
                strap_width_mm: 18.0
                wire: false
              surface: null
          contact:
            $ref: '#/components/schemas/BraContactSpec'
            default:
              augmentation_tol_mm: 0.0
              friction: 0.0
              penalty_kpa_per_mm: 10.0
              search_radius_mm: 25.0
              two_pass: false
          kind:
            const: bra_fit
            type: string
          motion:
            anyOf:
            - $ref: '#/components/schemas/BraMotionSpec'
            - type: 'null'
            default: null
            description: |-
              The bra in motion: the subject walking (or running) under a recorded clavicle track,
              without and with the bra, from the two standing fits.
          solver:
            $ref: '#/components/schemas/SolverSpec'
            default:
              divergence_ratio: 100000000.0
              energy_tol: 1e-6
              line_search: true
              max_increment: null
              max_iterations: 20
              min_increment: 0.0001
              predictor: true
              residual_tol: 1e-8
              stabilization: null
              tangent: auto
          steps:
            default: 5
            description: Initial load steps of the ramp that brings in gravity and the pre-tension together.
            format: uint
            minimum: 0
            type: integer
          subject:
            $ref: '#/components/schemas/BraSubjectSpec'
        required:
        - kind
        - subject
        type: object
      title: JobSpec
    LeanProfile:
      additionalProperties: false
      description: |-
        The lean of a twin experiment: standing at `theta_start_deg`, a smooth (cosine) lean to
        `theta_end_deg` over `lean_s`, then a hold.
      properties:
        frame_rate_hz:
          default: 100.0
          format: double
          type: number
        hold_s:
          default: 0.2
          format: double
          type: number
        lean_s:
          default: 3.0
          format: double
          type: number
        standing_s:
          default: 0.3
          format: double
          type: number
        theta_end_deg:
          default: 45.0
          format: double
          type: number
        theta_start_deg:
          default: 1.87
          format: double
          type: number
      type: object
    LesionSpec:
      oneOf:
      - additionalProperties: false
        properties:
          center_mm:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          material:
            $ref: '#/components/schemas/MaterialSpec'
          model:
            const: specific_elements
            type: string
          radius_mm:
            format: double
            type: number
        required:
        - model
        - center_mm
        - radius_mm
        - material
        type: object
      - additionalProperties: false
        properties:
          center_mm:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          model:
            const: single_node
            type: string
        required:
        - model
        - center_mm
        type: object
      - additionalProperties: false
        properties:
          model:
            const: conformal
            type: string
          region:
            type: string
        required:
        - model
        - region
        type: object
      - additionalProperties: false
        properties:
          material:
            $ref: '#/components/schemas/MaterialSpec'
          mesh:
            $ref: '#/components/schemas/MeshSource'
          model:
            const: embedded
            type: string
        required:
        - model
        - mesh
        - material
        type: object
    LoadCurve:
      description: |-
        `(t, scale)` points, `t` increasing; constant extrapolation outside. The default is the
        ramp `(0, 0) -> (1, 1)`.
      items:
        items:
          format: double
          type: number
        maxItems: 2
        minItems: 2
        type: array
      type: array
    MarkerMap:
      additionalProperties: false
      description: Which trace marker plays which role.
      properties:
        LPSIS:
          default: LPSIS
          type: string
        RPSIS:
          default: RPSIS
          type: string
        T7:
          default: T7
          type: string
        clavicle:
          default: clavicle
          type: string
        nipple_left:
          default: nipple_left
          type: string
        nipple_right:
          default: nipple_right
          type: string
      type: object
    MaterialSpec:
      description: |-
        A material; volumetric stiffness by `nu` or `d1_per_kpa` (exactly one, for the
        hyperelastic models).
      oneOf:
      - additionalProperties: false
        properties:
          c10_kpa:
            format: double
            type: number
          d1_per_kpa:
            format: double
            type:
            - number
            - 'null'
          density_kg_m3:
            default: 1000.0
            format: double
            type: number
          model:
            const: neo_hookean
            type: string
          nu:
            format: double
            type:
            - number
            - 'null'
        required:
        - model
        - c10_kpa
        type: object
      - additionalProperties: false
        properties:
          c01_kpa:
            default: 0.0
            format: double
            type: number
          c02_kpa:
            default: 0.0
            format: double
            type: number
          c10_kpa:
            format: double
            type: number
          c11_kpa:
            default: 0.0
            format: double
            type: number
          c20_kpa:
            default: 0.0
            format: double
            type: number
          d1_per_kpa:
            format: double
            type:
            - number
            - 'null'
          density_kg_m3:
            default: 1000.0
            format: double
            type: number
          model:
            const: mooney_rivlin
            type: string
          nu:
            format: double
            type:
            - number
            - 'null'
        required:
        - model
        - c10_kpa
        type: object
      - additionalProperties: false
        properties:
          density_kg_m3:
            default: 1000.0
            format: double
            type: number
          e_kpa:
            format: double
            type: number
          model:
            const: elastic
            type: string
          nu:
            format: double
            type: number
        required:
        - model
        - e_kpa
        - nu
        type: object
    MeshSource:
      anyOf:
      - description: A built-in subject by name (`"phantom"`, see [`crate::builtin`]).
        type: string
      - description: '`{"file": "path/mesh.json"}`, relative to the spec file''s folder (command line only).'
        properties:
          file:
            type: string
        required:
        - file
        type: object
      - description: '`{"inline": {...native JSON mesh...}}`.'
        properties:
          inline: true
        required:
        - inline
        type: object
      - description: '`{"id": "..."}`: a mesh uploaded to the service (`POST /v1/meshes`).'
        properties:
          id:
            type: string
        required:
        - id
        type: object
      - description: |-
          `{"phantom": {"band_cm": 75, "cup": "D", "ptosis": 0.2, "edge_mm": 20}}`: the torso
          phantom generated to these measurements (each field defaults to the built-in
          `"phantom"`'s).
        properties:
          phantom:
            $ref: '#/components/schemas/PhantomSpec'
        required:
        - phantom
        type: object
      description: Where a mesh comes from.
    MotionSpec:
      description: The motion of a `dynamic` job.
      oneOf:
      - additionalProperties: false
        description: Forward lean driven by the back-line angle of the trace (seed 000 §3.2).
        properties:
          lean:
            additionalProperties: false
            properties:
              markers:
                $ref: '#/components/schemas/MarkerMap'
                default:
                  LPSIS: LPSIS
                  RPSIS: RPSIS
                  T7: T7
                  clavicle: clavicle
                  nipple_left: nipple_left
                  nipple_right: nipple_right
              trace:
                $ref: '#/components/schemas/TraceSource'
            required:
            - trace
            type: object
        required:
        - lean
        type: object
      - additionalProperties: false
        description: A prescribed lean profile (no trace).
        properties:
          lean_profile:
            $ref: '#/components/schemas/LeanProfile'
        required:
        - lean_profile
        type: object
      - additionalProperties: false
        description: Walking driven by the clavicle displacement of the trace (seed 000 §4.3).
        properties:
          walking:
            additionalProperties: false
            properties:
              markers:
                $ref: '#/components/schemas/MarkerMap'
                default:
                  LPSIS: LPSIS
                  RPSIS: RPSIS
                  T7: T7
                  clavicle: clavicle
                  nipple_left: nipple_left
                  nipple_right: nipple_right
              trace:
                $ref: '#/components/schemas/TraceSource'
            required:
            - trace
            type: object
        required:
        - walking
        type: object
    Objective:
      description: What the fixed-step stage fits.
      oneOf:
      - const: nipple_distance
        description: The paper's relative RMSE of dL over the angle grid (Eq. 19 as written).
        type: string
      - const: trajectories
        description: |-
          Least squares over all frames of the lean of both nipples' 3D displacement in the body
          frame (RMS, mm).
        type: string
    ObservedLesion:
      additionalProperties: false
      description: The lesion as seen in the biopsy (compressed) image, for the errors of Table 1.
      properties:
        centroid_mm:
          default: null
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type:
          - array
          - 'null'
        mesh:
          anyOf:
          - $ref: '#/components/schemas/MeshSource'
          - type: 'null'
          default: null
          description: The segmented compressed lesion as a tet mesh, for the surface overlap and Dice.
        surface:
          anyOf:
          - $ref: '#/components/schemas/SurfaceSource'
          - type: 'null'
          default: null
          description: '... or as its closed surface (STL file or inline), star-shaped about its centroid.'
      type: object
    PhantomSpec:
      additionalProperties: false
      description: The torso phantom's measurements (see `mammasim_fe::mesh::generate::TorsoPhantom`).
      properties:
        band_cm:
          default: 80.0
          description: Underbust band circumference, cm (65..=100).
          format: double
          type: number
        cup:
          default: C
          description: Cup letter, "A".."E".
          maxLength: 1
          minLength: 1
          type: string
        edge_mm:
          default: 20.0
          description: Element edge length, mm (2.5..=40).
          format: double
          type: number
        ptosis:
          default: 0.3
          description: Ptosis 0..=1.
          format: double
          type: number
        rim_cells:
          default: null
          description: |-
            Cells along each side of the breast patch for a deliberately coarse mesh (>= 4; omit
            for the regular mesh, at least 10).
          format: uint
          minimum: 0
          type:
          - integer
          - 'null'
      type: object
    PlateSpec:
      additionalProperties: false
      description: |-
        A rigid plate: the plane through `point_mm` with `normal` pointing towards the body, moved
        by `travel_mm` along its load curve (default: a ramp), touching the nodes of `nodes`.
      properties:
        curve:
          anyOf:
          - $ref: '#/components/schemas/LoadCurve'
          - type: 'null'
          default: null
        name:
          type: string
        nodes:
          description: Node set the plate may touch (e.g. the skin).
          type: string
        normal:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        penalty_mn_per_mm:
          default: null
          description: |-
            Penalty per node, mN/mm (default `100 mu_max h`, `h` the mean edge length of the
            mesh: a penetration of about h/100 under a nodal force mu h^2).
          format: double
          type:
          - number
          - 'null'
        point_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        travel_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - name
      - nodes
      - point_mm
      - normal
      - travel_mm
      type: object
    PrescribedSpec:
      additionalProperties: false
      properties:
        components:
          default: null
          description: Components that follow the displacement (default all).
          items:
            $ref: '#/components/schemas/Axis'
          type:
          - array
          - 'null'
        curve:
          anyOf:
          - $ref: '#/components/schemas/LoadCurve'
          - type: 'null'
          default: null
        displacement_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        set:
          type: string
      required:
      - set
      - displacement_mm
      type: object
    ReferenceSpec:
      additionalProperties: false
      description: |-
        `{"mesh": {"file": "volmesh3_compressed.vtk"}}`: the compressed breast in the breast
        mesh's node order (its node positions are the compressed ones).
      properties:
        mesh:
          $ref: '#/components/schemas/MeshSource'
      required:
      - mesh
      type: object
    SearchMethod:
      oneOf:
      - const: golden_section
        description: The paper's golden-section search (ratio 0.618, one point reused per step).
        type: string
      - const: brent
        description: Brent's method (parabolic steps with a golden-section safeguard), to `epsilon`.
        type: string
    SkinSpec:
      additionalProperties: false
      description: |-
        `{"surface": "skin", "thickness_mm": 1.0, "young_kpa": 650, "poisson": 0.3}`: a
        St. Venant–Kirchhoff membrane on the facet set `surface` (default `skin`), sharing its
        nodes (no bending stiffness).
      properties:
        poisson:
          format: double
          type: number
        surface:
          default: skin
          type: string
        thickness_mm:
          format: double
          type: number
        young_kpa:
          format: double
          type: number
      required:
      - thickness_mm
      - young_kpa
      - poisson
      type: object
    SolverSpec:
      additionalProperties: false
      description: |-
        The `solver` section: every knob of the static solver but `steps` (which sits at the top
        of the spec). Each one's default, unit and when it matters are the solver's table
        ([`mammasim_fe::solver::KNOBS`], rendered in README.md); the defaults come from
        [`StaticOptions::default`] and nowhere else.
      properties:
        divergence_ratio:
          default: 100000000.0
          format: double
          type: number
        energy_tol:
          default: 1e-6
          format: double
          type: number
        line_search:
          default: true
          type: boolean
        max_increment:
          default: null
          format: double
          type:
          - number
          - 'null'
        max_iterations:
          default: 20
          format: uint
          minimum: 0
          type: integer
        min_increment:
          default: 0.0001
          format: double
          type: number
        predictor:
          default: true
          type: boolean
        residual_tol:
          default: 1e-8
          format: double
          type: number
        stabilization:
          default: null
          description: |-
            Absent: the job kind's default (`bra_fit`:
            [`mammasim_study::bra_fit::BRA_FIT_STABILIZATION`], otherwise the solver's).
          format: double
          type:
          - number
          - 'null'
        tangent:
          $ref: '#/components/schemas/TangentUpdate'
          default: auto
      type: object
    StaticSpec:
      additionalProperties: false
      properties:
        element:
          $ref: '#/components/schemas/ElementChoice'
          default: default
        fixed:
          default: []
          description: 'Fixed node sets: a set name (all components) or `{"set", "components"}`.'
          items:
            $ref: '#/components/schemas/FixedSpec'
          type: array
        gravity_m_s2:
          default:
          - 0.0
          - 0.0
          - 0.0
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        landmarks:
          default: []
          description: 'Landmarks to report: one-node sets or named points of the mesh.'
          items:
            type: string
          type: array
        materials:
          additionalProperties:
            $ref: '#/components/schemas/MaterialSpec'
          description: Materials keyed by region name.
          type: object
        mesh:
          $ref: '#/components/schemas/MeshSource'
        plates:
          default: []
          description: Frictionless rigid plates (compression paddles) acting on node sets.
          items:
            $ref: '#/components/schemas/PlateSpec'
          type: array
        prescribed:
          default: []
          items:
            $ref: '#/components/schemas/PrescribedSpec'
          type: array
        pressures:
          default: []
          items:
            $ref: '#/components/schemas/SurfaceLoadSpec'
          type: array
        skin:
          anyOf:
          - $ref: '#/components/schemas/SkinSpec'
          - type: 'null'
          default: null
          description: |-
            A skin membrane over a surface of the mesh (seed 001 puts the skin over the breast as
            shells; seed 003 as a thin layer): in-plane stiffness only, tied to the surface nodes.
        solver:
          $ref: '#/components/schemas/SolverSpec'
          default:
            divergence_ratio: 100000000.0
            energy_tol: 1e-6
            line_search: true
            max_increment: null
            max_iterations: 20
            min_increment: 0.0001
            predictor: true
            residual_tol: 1e-8
            stabilization: null
            tangent: auto
        steps:
          default: 10
          format: uint
          minimum: 0
          type: integer
        tractions:
          default: []
          items:
            $ref: '#/components/schemas/TractionSpec'
          type: array
      required:
      - mesh
      - materials
      type: object
    SubjectSpec:
      additionalProperties: false
      description: The body of a lean or walking study.
      properties:
        attached:
          default: posterior
          description: 'Node set attached to the rigid torso (default: `posterior`).'
          type: string
        back_landmarks:
          $ref: '#/components/schemas/BackLandmarks'
          default:
            lpsis: LPSIS
            rpsis: RPSIS
            t7: T7
          description: Landmarks of the lean axis (L1 = midpoint of the PSIS) and the back line.
        element:
          $ref: '#/components/schemas/ElementChoice'
          default: default
        materials:
          additionalProperties:
            $ref: '#/components/schemas/MaterialSpec'
          description: Materials keyed by region name, at alpha = 1 (the initial set).
          type: object
        mesh:
          $ref: '#/components/schemas/MeshSource'
        nipples:
          default:
          - nipple_left
          - nipple_right
          description: One-node sets of the left and right nipple.
          items:
            type: string
          maxItems: 2
          minItems: 2
          type: array
        scaled_regions:
          default:
          - breast
          description: 'Regions whose coefficients are divided by alpha (default: `breast`).'
          items:
            type: string
          type: array
        skin:
          anyOf:
          - $ref: '#/components/schemas/SkinSpec'
          - type: 'null'
          default: null
          description: |-
            A skin membrane over a surface of the mesh, as in a `static` job (not scaled by
            alpha; its rest shape follows the unloaded reference).
      required:
      - mesh
      - materials
      type: object
    SurfaceLoadSpec:
      additionalProperties: false
      properties:
        curve:
          anyOf:
          - $ref: '#/components/schemas/LoadCurve'
          - type: 'null'
          default: null
        pressure_kpa:
          format: double
          type: number
        surface:
          description: Facet set name.
          type: string
      required:
      - surface
      - pressure_kpa
      type: object
    SurfaceSource:
      anyOf:
      - properties:
          file:
            type: string
        required:
        - file
        type: object
      - properties:
          triangles:
            items:
              items:
                format: uint
                minimum: 0
                type: integer
              maxItems: 3
              minItems: 3
              type: array
            type: array
          vertices:
            items:
              items:
                format: double
                type: number
              maxItems: 3
              minItems: 3
              type: array
            type: array
        required:
        - vertices
        - triangles
        type: object
      description: A surface given by file (STL, OBJ; command line only) or inline.
    SyntheticSpec:
      additionalProperties: false
      properties:
        alpha:
          format: double
          type: number
        noise_mm:
          default: 0.5
          format: double
          type: number
        profile:
          $ref: '#/components/schemas/LeanProfile'
          default:
            frame_rate_hz: 100.0
            hold_s: 0.2
            lean_s: 3.0
            standing_s: 0.3
            theta_end_deg: 45.0
            theta_start_deg: 1.87
        seed:
          default: 0
          format: uint64
          minimum: 0
          type: integer
      required:
      - alpha
      type: object
    TangentUpdate:
      description: When the tangent is factorized.
      oneOf:
      - const: auto
        description: '`Full` below [`LAGGED_FROM_EQUATIONS`] free unknowns, `Lagged` from there on.'
        type: string
      - const: full
        description: Factorize the current tangent at every iteration.
        type: string
      - const: lagged
        description: |-
          Solve the current tangent by GMRES preconditioned with the last factorization;
          factorize again when GMRES needs more than
          [`KRYLOV_REFRESH`](super::rules::KRYLOV_REFRESH) iterations or fails.
        type: string
    TargetSurfaceSpec:
      additionalProperties: false
      properties:
        nodes:
          default: null
          description: |-
            Node set whose surface nodes follow the target (default: every boundary node); fixed
            nodes and nodes inside the body are left out.
          type:
          - string
          - 'null'
        surface:
          $ref: '#/components/schemas/SurfaceSource'
      required:
      - surface
      type: object
    TraceSource:
      anyOf:
      - description: '`{"file": "lean.trc"}` (TRC or CSV), relative to the spec file (command line only).'
        properties:
          file:
            type: string
        required:
        - file
        type: object
      - description: '`{"id": "…"}`: a trace uploaded with `POST /v1/traces`.'
        properties:
          id:
            type: string
        required:
        - id
        type: object
      - description: '`{"inline": {"times_s": [...], "markers": {"name": [[x, y, z] | null, ...]}}}`.'
        properties:
          inline:
            $ref: '#/components/schemas/InlineTrace'
        required:
        - inline
        type: object
      - description: |-
          `{"synthetic": {...}}`: a twin-experiment trace generated by the model at a known
          alpha, with Gaussian marker noise (made when the job runs).
        properties:
          synthetic:
            $ref: '#/components/schemas/SyntheticSpec'
        required:
        - synthetic
        type: object
      description: Where a motion-capture trace comes from.
    TractionSpec:
      additionalProperties: false
      properties:
        curve:
          anyOf:
          - $ref: '#/components/schemas/LoadCurve'
          - type: 'null'
          default: null
        surface:
          type: string
        traction_kpa:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - surface
      - traction_kpa
      type: object
    UncertaintySettings:
      additionalProperties: false
      properties:
        confidence:
          default: 0.95
          description: Confidence level of the interval.
          format: double
          type: number
        draws:
          default: 200
          description: Bootstrap draws (0 disables the interval).
          format: uint
          minimum: 0
          type: integer
        drive_draws:
          default: 4
          description: |-
            Extra simulations at the best alpha with re-noised drives (0: the drive's noise is
            ignored).
          format: uint
          minimum: 0
          type: integer
        seed:
          default: 1
          format: uint64
          minimum: 0
          type: integer
      type: object
    UnloadMethod:
      oneOf:
      - const: none
        description: Use the scanned shape as the stress-free reference.
        type: string
      - const: inverse_gravity
        description: The paper's reversed-gravity approximation.
        type: string
      - const: exact
        description: Fixed-point inverse until the re-loaded shape matches the scan (the default).
        type: string
    UnloadOptions:
      additionalProperties: false
      properties:
        max_iterations:
          default: 40
          format: uint
          minimum: 0
          type: integer
        method:
          $ref: '#/components/schemas/UnloadMethod'
          default: exact
        tolerance_mm:
          default: 0.01
          description: Largest nodal mismatch accepted by the exact inverse, mm.
          format: double
          type: number
      type: object
    WalkingSpec:
      additionalProperties: false
      properties:
        markers:
          $ref: '#/components/schemas/MarkerMap'
          default:
            LPSIS: LPSIS
            RPSIS: RPSIS
            T7: T7
            clavicle: clavicle
            nipple_left: nipple_left
            nipple_right: nipple_right
        trace:
          $ref: '#/components/schemas/TraceSource'
      required:
      - trace
      type: object
