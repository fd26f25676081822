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
          application/json:
            schema: {$ref: "#/components/schemas/NativeMesh"}
            examples:
              two_tets:
                summary: two tets sharing a face, in two regions, with a posterior node set and a nipple landmark
                value:
                  nodes: [[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10], [10, 10, 10]]
                  tets: [[0, 1, 2, 3], [4, 1, 3, 2]]
                  regions: [fat, gland]
                  tet_region: [0, 1]
                  node_sets: {posterior: [0, 1, 2], nipple: [4]}
                  facet_sets: {back: [[0, 2, 1]]}
                  landmarks: {sternum: [5, 5, 5]}
          application/octet-stream:
            schema: {type: string, format: binary, description: "a .msh (format=msh or Content-Type application/x-gmsh), .vtu, .vtk or .inp file"}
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
  /v1/phantoms:
    post:
      summary: Generate the torso phantom to a subject's measurements and store it as a mesh (as an upload would); jobs name it by its id
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PhantomRequest"}
            examples:
              coarse:
                summary: a fast coarse phantom, cup D
                value: {band_cm: 75, cup: D, ptosis: 0.2, edge_mm: 20, rim_cells: 4, name: subject 7}
      responses:
        "201":
          description: generated and stored; Location names the mesh
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/MeshSummary"}}}
          links:
            summary: {operationId: getMesh, parameters: {id: "$response.body#/id"}}
        "400": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/implants:
    get:
      summary: The built-in implant catalogue (generic round implants, not a manufacturer's); an implant job names an entry by its id
      responses:
        "200":
          description: every entry
          content:
            application/json:
              schema:
                type: object
                required: [implants]
                properties:
                  implants:
                    type: array
                    items:
                      type: object
                      required: [id, profile, volume_ml, width_mm, projection_mm]
                      properties:
                        id: {type: string}
                        profile: {type: string, enum: [low, moderate, high, extra_high]}
                        volume_ml: {type: number}
                        width_mm: {type: number}
                        projection_mm: {type: number}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/traces:
    post:
      summary: Upload motion capture (.trc or CSV with time and <marker>_x/_y/_z columns)
      parameters:
        - {name: format, in: query, schema: {enum: [trc, csv], default: trc}}
        - {name: name, in: query, schema: {type: string}}
      requestBody:
        required: true
        content:
          text/plain:
            schema: {type: string, description: "the .trc (format=trc, the default) or CSV (format=csv) file"}
            examples:
              trc:
                summary: two markers at 100 Hz, three frames, the sternum missing in the second
                value: "PathFileType\t4\t(X/Y/Z)\tlean.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n100\t100\t3\t2\tmm\t100\t1\t3\nFrame#\tTime\tnipple_left\t\t\tsternum\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0.00\t81.5\t-20.5\t103.5\t0\t0\t0\n2\t0.01\t81.6\t-20.7\t103.4\t\t\t\n3\t0.02\t81.7\t-20.9\t103.3\t0.1\t0\t0\n"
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
          description: "the result document: the report of the job's kind (schema JobResult, one per kind), its curves and artifacts"
          content: {application/json: {schema: {$ref: "#/components/schemas/JobResult"}}}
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
      summary: Deformed mesh of a job (displacement, pressure; region, J, stresses, energy), its deformed skin as STL, or its boundary for the browser's 3D view (view, a compact binary, crates/io/src/view_surface.rs); the artifacts `mammasim run` writes
      parameters:
        - {$ref: "#/components/parameters/id"}
        - {name: format, in: query, schema: {enum: [vtu, json, stl, view], default: vtu}, description: "view: the boundary surface with displacement and nodal fields (MSVIEW01: a JSON header, then little-endian f32 positions, f32 displacement, u32 triangles, f32 fields); breast, lesion and bra parts"}
        - {name: frame, in: query, schema: {type: integer, minimum: 0, default: 0}}
        - {name: part, in: query, description: "breast; the lesion of a compression job (vtu: lesion mesh with displacement; json: deformed surface; stl); partial: the state a compression stopped by its budget reached (vtu, json); bra: a bra fit's fabric with strain and membrane force per triangle (vtu, stl); skin: a bra fit's skin with the contact pressure per node and face (vtu); wires: a bra fit's under-wires and gore with axial force and bending moment per beam (vtu); implant: an implant job's solid implants with their displacement from where they were set in, von Mises stress and pressure (vtu, stl, view)", schema: {enum: [breast, lesion, partial, bra, skin, wires, implant], default: breast}}
      responses:
        "200":
          description: the mesh
          content:
            model/vtu+xml: {}
            application/json: {schema: {type: object}}
            model/stl: {}
            application/vnd.mammasim.view: {}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/curves/{name}:
    get:
      operationId: getJobCurve
      summary: A named curve of the result, one of its `curves` (static - residual; compression - residual, plate_force; implant - residual, pocket_pressure; dynamic - nipple_distance or walking; calibrate - rmse, dl_curves, trajectories), JSON columns or CSV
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
        kind: {enum: [static, dynamic, calibrate, compression, bra_fit, implant]}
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
        source_format: {enum: [json, msh, vtu, vtk, inp, phantom]}
        phantom: {type: object, description: "the measurements a generated phantom was made to (POST /v1/phantoms)"}
        nodes: {type: integer}
        tets: {type: integer}
        regions: {type: array, items: {type: object, required: [name], properties: {name: {type: string}, tets: {type: integer}, volume_ml: {type: number}}}}
        node_sets: {type: [array, object]}
        facet_sets: {type: [array, object]}
        landmarks: {type: [array, object]}
        quality: {type: object}
        warnings: {type: array, items: {type: string}}
    PhantomRequest:
      type: object
      additionalProperties: false
      description: "The torso phantom's measurements, each defaulting to the built-in phantom's (as a job's {\"phantom\": ...} mesh: PhantomSpec), and a name for the stored mesh"
      properties:
        name: {type: [string, "null"], maxLength: 200}
        band_cm: {type: number, minimum: 65, maximum: 100, description: "underbust band circumference, cm"}
        cup: {enum: [A, B, C, D, E], description: "cup letter"}
        ptosis: {type: number, minimum: 0, maximum: 1}
        edge_mm: {type: number, minimum: 5, maximum: 40, description: "element edge length, mm"}
        rim_cells: {type: [integer, "null"], minimum: 4, maximum: 10, description: "cells along each side of the breast patch for a deliberately coarse mesh; omit for the regular mesh"}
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
    # --- generated from the Rust types: MAMMASIM_BLESS=1 cargo test --test docs; do not edit below ---
    Alignment:
      description: |-
        How the scan was aligned: the motion that takes the model's frame to the scan's, and the
        chest-wall points' distance to the scan after it.
      properties:
        angle_deg:
          description: The rotation's angle, degrees, and the translation's length, mm.
          format: double
          type: number
        iterations:
          format: uint
          minimum: 0
          type: integer
        model_to_scan:
          $ref: '#/components/schemas/RigidMotion'
        points:
          format: uint
          minimum: 0
          type: integer
        rms_mm:
          description: RMS of the chest-wall points' distance to the scan after alignment, mm.
          format: double
          type: number
        shift_mm:
          format: double
          type: number
      required:
      - model_to_scan
      - angle_deg
      - shift_mm
      - rms_mm
      - points
      - iterations
      type: object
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
    BraMotionReport:
      description: |-
        The same bra in motion: the body walking without and with it (seed 001's question, which
        its paper does not answer: how much does the bra hold the breast).
      properties:
        amplitude_with_bra_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        amplitude_without_bra_mm:
          description: |-
            Peak-to-peak displacement of the nipple relative to the torso (its motion minus the
            drive's) per axis (x, y, z), mm: the breast's own bounce, as bra studies measure it.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        reduction_pct:
          description: How much less the nipple moves in the bra, per axis, % of its motion without.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        with_bra:
          $ref: '#/components/schemas/WalkingReport'
        without_bra:
          $ref: '#/components/schemas/WalkingReport'
      required:
      - without_bra
      - with_bra
      - amplitude_without_bra_mm
      - amplitude_with_bra_mm
      - reduction_pct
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
            displacement_tol: 0.0001
            drive_knot_s: null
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
    Breast:
      description: Which breast of a torso phantom.
      enum:
      - left
      - right
      type: string
    BustPoints:
      description: The bust points (nipples) with and without the bra.
      properties:
        left_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        left_without_bra_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        nipple_distance_mm:
          description: Nipple-to-nipple distance (seed 000's east–west spread), mm, with and without.
          format: double
          type: number
        nipple_distance_without_bra_mm:
          format: double
          type: number
        right_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        right_without_bra_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        uplift_mm:
          description: Rise of each nipple over its height without the bra, mm (left, right).
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
      required:
      - left_mm
      - right_mm
      - left_without_bra_mm
      - right_without_bra_mm
      - uplift_mm
      - nipple_distance_mm
      - nipple_distance_without_bra_mm
      type: object
    CalibratedMaterial:
      description: Mooney–Rivlin (or neo-Hookean) coefficients of a calibrated region, kPa.
      properties:
        bulk_modulus_kpa:
          format: double
          type: number
        c01_kpa:
          format: double
          type: number
        c02_kpa:
          format: double
          type: number
        c10_kpa:
          format: double
          type: number
        c11_kpa:
          format: double
          type: number
        c20_kpa:
          format: double
          type: number
        region:
          type: string
      required:
      - region
      - c10_kpa
      - c01_kpa
      - c11_kpa
      - c20_kpa
      - c02_kpa
      - bulk_modulus_kpa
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
            displacement_tol: 0.0001
            drive_knot_s: null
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
          anyOf:
          - $ref: '#/components/schemas/Objective'
          - type: 'null'
          default: null
          description: |-
            What picks `best_alpha` in the fixed-step stage: one objective, or none (the
            default): the one whose confidence interval is identifiable and narrowest
            ([`choose_objective`]).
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
            drive_draws: 1
            seed: 1
          description: Bootstrap of the confidence interval of alpha.
        unload:
          $ref: '#/components/schemas/UnloadOptions'
          default:
            max_iterations: 40
            method: exact
            tolerance_mm: 0.01
      type: object
    CalibrationTimings:
      properties:
        drive_noise_s:
          description: The simulations that check the linearized drive-noise effect.
          format: double
          type: number
        dynamic_stage_s:
          format: double
          type: number
        static_stage_s:
          format: double
          type: number
        total_s:
          format: double
          type: number
      required:
      - static_stage_s
      - dynamic_stage_s
      - drive_noise_s
      - total_s
      type: object
    CentroidError:
      description: Error of a predicted lesion centroid against an observed one (seed 002, Table 1).
      properties:
        magnitude_mm:
          description: Euclidean distance between the two centroids, mm.
          format: double
          type: number
        per_axis_mm:
          description: '`|predicted_k - observed_k|` for each axis, mm.'
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - per_axis_mm
      - magnitude_mm
      type: object
    ComponentKindSpec:
      description: What a component of an uploaded bra is.
      enum:
      - band
      - cup
      - strap
      type: string
    ComponentReport:
      description: One component's numbers.
      properties:
        contact_area_cm2:
          description: Skin area it presses on, cm^2.
          format: double
          type: number
        max_force_n_per_m:
          format: double
          type: number
        max_pressure_kpa:
          description: Largest skin pressure under it, kPa.
          format: double
          type: number
        max_strain:
          description: Largest principal fabric strain from rest (Green), and largest membrane force, N/m.
          format: double
          type: number
        normal_force_n:
          description: Total normal force it puts on the skin, N.
          format: double
          type: number
      required:
      - contact_area_cm2
      - max_pressure_kpa
      - normal_force_n
      - max_strain
      - max_force_n_per_m
      type: object
    CostEstimate:
      properties:
        equations:
          format: uint
          minimum: 0
          type: integer
        increments:
          format: double
          type: number
        iterations:
          format: double
          type: number
        minutes:
          format: double
          type: number
        seconds_per_iteration:
          format: double
          type: number
        tets:
          format: uint
          minimum: 0
          type: integer
      required:
      - equations
      - tets
      - increments
      - iterations
      - seconds_per_iteration
      - minutes
      type: object
    DirectionRmse:
      description: |-
        Per-direction RMSE of the nipple displacement, percent of the measured peak-to-peak
        range in that direction (Table 4 reports x and y; z depends on the arms, §4.3).
      properties:
        x_pct:
          format: double
          type: number
        y_pct:
          format: double
          type: number
        z_pct:
          format: double
          type: number
      required:
      - x_pct
      - y_pct
      - z_pct
      type: object
    DriveCheck:
      description: |-
        One re-simulation under a re-noised drive against the linearized effect of that drive
        ([`super::drive_sensitivity`]): RMS of the simulated change and of its misfit.
      properties:
        dl_change_pct:
          description: RMS change of dL on the angle grid, percent points.
          format: double
          type: number
        dl_misfit_pct:
          description: RMS of the linearized minus the simulated change of dL, percent points.
          format: double
          type: number
        trajectories_change_mm:
          description: RMS change of the body-frame trajectories, mm.
          format: double
          type: number
        trajectories_misfit_mm:
          description: RMS of the linearized minus the simulated change of the trajectories, mm.
          format: double
          type: number
      required:
      - dl_change_pct
      - dl_misfit_pct
      - trajectories_change_mm
      - trajectories_misfit_mm
      type: object
    DynamicEvaluation:
      description: One dynamic evaluation (a column of Table 3, a curve of Fig. 7/8).
      properties:
        alpha:
          format: double
          type: number
        dl_fem_pct:
          description: dL_fem on the angle grid, percent.
          items:
            format: double
            type: number
          type: array
        newton_iterations:
          format: uint
          minimum: 0
          type: integer
        rmse:
          $ref: '#/components/schemas/RelativeRmse'
        steps:
          format: uint
          minimum: 0
          type: integer
        trajectory_rms_mm:
          description: RMS over the frames of the lean of both nipples' 3D body-frame displacement error, mm.
          format: double
          type: number
        unload:
          $ref: '#/components/schemas/UnloadReport'
        wall_s:
          format: double
          type: number
      required:
      - alpha
      - rmse
      - trajectory_rms_mm
      - dl_fem_pct
      - steps
      - newton_iterations
      - unload
      - wall_s
      type: object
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
        displacement_tol:
          default: 0.0001
          description: |-
            Also converged once the residual is below `sqrt(residual_tol)` and the step is
            predicted to be within this fraction of the mean edge length of its solution (0: off).
          format: double
          type: number
        drive_knot_s:
          default: null
          description: |-
            Knot spacing (s) of the spline through the measured drive (lean angle, clavicle), so
            that marker noise does not reach the torso acceleration (a second derivative)
            amplified by 1/h^2; none (the default): chosen per drive by [`auto_knot_spacing`].
          format: double
          type:
          - number
          - 'null'
        dt_s:
          default: 0.02
          description: Time step, s (1e-4..=1).
          format: double
          maximum: 1.0
          minimum: 0.0001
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
        description: |-
          The locking-free default for tissue: the Herrmann/MINI mixed tet; in a compression,
          the quadratic tet10 where the lesion model and the budget allow it (under compression
          MINI's lesion travel is 2.5 times as far off on the same mesh).
        type: string
    ExperimentSummary:
      description: The experiment as the calibration sees it (Fig. 7/8 "Exp" curves).
      properties:
        dl_exp_pct:
          items:
            format: double
            type: number
          type: array
        dl_exp_static_pct:
          format: double
          type: number
        filter_window:
          format: uint
          minimum: 0
          type: integer
        frames:
          format: uint
          minimum: 0
          type: integer
        gaps_filled:
          format: uint
          minimum: 0
          type: integer
        grid_deg:
          description: Angle grid actually used (degrees) and dL_exp on it (percent).
          items:
            format: double
            type: number
          type: array
        l0_mm:
          format: double
          type: number
        lean_phase_s:
          description: Time span of the lean phase driven in the dynamic stage, s.
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
        lean_times_s:
          description: |-
            Frame times of the lean phase, s, and both nipples' measured body-frame displacement
            (left x, y, z, right x, y, z; mm) at them.
          items:
            format: double
            type: number
          type: array
        nipple_body_mm:
          items:
            items:
              format: double
              type: number
            maxItems: 6
            minItems: 6
            type: array
          type: array
        static_angles_deg:
          description: 'Postures of the static stage: initial and end angle (degrees).'
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
      required:
      - frames
      - filter_window
      - gaps_filled
      - l0_mm
      - grid_deg
      - dl_exp_pct
      - static_angles_deg
      - dl_exp_static_pct
      - lean_phase_s
      - lean_times_s
      - nipple_body_mm
      type: object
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
    Factorization:
      enum:
      - cholesky
      - ldlt
      - lu
      type: string
    FillSpec:
      description: What fills the pockets once they are inflated to the implants' volume.
      oneOf:
      - additionalProperties: false
        description: 'Nothing: each pocket held open at its implant''s volume by its pressure (Ω₁).'
        properties:
          type:
            const: none
            type: string
        required:
        - type
        type: object
      - additionalProperties: false
        description: |-
          A silicone gel of bulk modulus `bulk_modulus_kpa`: the volume gives way under the
          pressure, `V = V_t (1 − p / K)`.
        properties:
          bulk_modulus_kpa:
            format: double
            type: number
          type:
            const: gel
            type: string
        required:
        - type
        - bulk_modulus_kpa
        type: object
      - additionalProperties: false
        description: |-
          Seed 003's implants: meshed in the inflated pockets, tied to their walls and
          stress-free there; then the pockets' pressure is released and breast and implants
          settle together (Ω₁ → Ω₂). `material` default: neo-Hookean C10 0.71 kPa, nu 0.495,
          1000 kg/m³; `layers` of tets between the walls, 0 (default): as many as the pocket's
          depth takes, up to 8.
        properties:
          layers:
            default: 0
            format: uint
            maximum: 8
            minimum: 0
            type: integer
          material:
            $ref: '#/components/schemas/MaterialSpec'
            default:
              c10_kpa: 0.71
              d1_per_kpa: null
              density_kg_m3: 1000.0
              model: neo_hookean
              nu: 0.495
          type:
            const: solid
            type: string
        required:
        - type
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
    FootprintSpec:
      anyOf:
      - description: 'Under a torso phantom''s breast: `fraction` (0.2 to 1, default 0.8) of its base radius.'
        properties:
          breast:
            $ref: '#/components/schemas/Breast'
          fraction:
            description: Default 0.8, or with an `implant` its width.
            format: double
            maximum: 1.0
            minimum: 0.2
            type:
            - number
            - 'null'
        required:
        - breast
        type: object
      - description: |-
          An ellipse on any mesh: centre, normal of its plane, semi-axes (the first horizontal)
          and how far from the plane a cut face may lie, mm.
        properties:
          centre_mm:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          depth_mm:
            default: 20.0
            format: double
            type: number
          normal:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          radii_mm:
            items:
              format: double
              type: number
            maxItems: 2
            minItems: 2
            type: array
        required:
        - centre_mm
        - normal
        - radii_mm
        type: object
      - description: |-
          The faces of a facet set of the mesh (a planner's marked pocket surface), those of
          them between the two regions.
        properties:
          facet_set:
            type: string
        required:
        - facet_set
        type: object
      description: Where a pocket is cut.
    GroupDistance:
      description: The distance of one group of predicted nodes (a breast) to the scan.
      properties:
        max_mm:
          format: double
          type: number
        mean_mm:
          description: Mean of the node-to-closest-point vectors per axis, mm (a systematic shift).
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        name:
          type: string
        nodes:
          format: uint
          minimum: 0
          type: integer
        rms_mm:
          description: Seed 003 Eq. 3, mm.
          format: double
          type: number
      required:
      - name
      - nodes
      - rms_mm
      - max_mm
      - mean_mm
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
    GssStep:
      description: |-
        One row of the golden-section table (Table 2 of the paper).
    
        Rows are numbered from 1. The last row of a finished search is the interval that met
        the stopping criterion and has no points or values. While a search is running, the last
        row is the current step, with `f1`/`f2` `None` for the values not yet told.
      properties:
        a:
          format: double
          type: number
        alpha1:
          format: double
          type:
          - number
          - 'null'
        alpha2:
          format: double
          type:
          - number
          - 'null'
        b:
          format: double
          type: number
        f1:
          format: double
          type:
          - number
          - 'null'
        f2:
          format: double
          type:
          - number
          - 'null'
        step:
          format: uint
          minimum: 0
          type: integer
        width:
          description: b − a.
          format: double
          type: number
      required:
      - step
      - a
      - b
      - alpha1
      - alpha2
      - f1
      - f2
      - width
      type: object
    ImplantChoice:
      anyOf:
      - type: string
      - properties:
          projection_mm:
            format: double
            type: number
          volume_ml:
            format: double
            type: number
          width_mm:
            format: double
            type: number
        required:
        - volume_ml
        - width_mm
        - projection_mm
        type: object
      - properties:
          surface:
            $ref: '#/components/schemas/SurfaceSource'
        required:
        - surface
        type: object
      description: |-
        An implant by catalogue id, by its dimensions, or by its closed surface (a scan or a
        design: STL, OBJ, inline) in its own frame, base on z = 0 and axis +z.
    ImplantPocketSpec:
      additionalProperties: false
      properties:
        footprint:
          $ref: '#/components/schemas/FootprintSpec'
        implant:
          anyOf:
          - $ref: '#/components/schemas/ImplantChoice'
          - type: 'null'
          description: |-
            The implant by its dimensions: a catalogue id (`"round_moderate_350"`; the built-in
            catalogue is generic: `mammasim_jobs::implant_catalogue`) or `{"volume_ml", "width_mm",
            "projection_mm"}`. Its volume is the pocket's, its width the footprint's (under a
            phantom's breast, unless `fraction` is given) and a solid implant settles towards its
            dome. Instead of `volume_ml`.
        lower_region:
          default: chestwall
          description: The region under the pocket.
          type: string
        name:
          type: string
        upper_region:
          default: breast
          description: The region the pocket lifts off it.
          type: string
        volume_ml:
          description: The implant's volume, mL (cc), above 0 and at most 1500; or `implant`.
          format: double
          maximum: 1500.0
          minimum: 0.0
          type:
          - number
          - 'null'
      required:
      - name
      - footprint
      type: object
    ImplantResult:
      description: A solid implant set into its inflated pocket, after the pocket's pressure was released.
      properties:
        mean_pressure_kpa:
          description: Its mean pressure once settled, volume-weighted (what holds the pocket open), kPa.
          format: double
          type: number
        name:
          type: string
        nodes:
          description: Nodes of its own (its surface's are the pocket's).
          format: uint
          minimum: 0
          type: integer
        placed_volume_ml:
          description: Its volume where it was set in (the inflated pocket's), mL.
          format: double
          type: number
        projection_mm:
          description: |-
            Its height once settled along the footprint's normal, from the footprint's centre on the
            chest to the implant's highest point, mm (against a catalogue entry's projection).
          format: double
          type: number
        settle_max_mm:
          description: 'How far the pocket''s wall moved as it settled: largest and RMS over its nodes, mm.'
          format: double
          type: number
        settle_rms_mm:
          format: double
          type: number
        shape:
          anyOf:
          - $ref: '#/components/schemas/ImplantShape'
          - type: 'null'
          description: The implant's own shape, when it was given by its dimensions.
        tets:
          format: uint
          minimum: 0
          type: integer
        volume_ml:
          description: Its volume once settled, mL.
          format: double
          type: number
      required:
      - name
      - tets
      - nodes
      - placed_volume_ml
      - volume_ml
      - mean_pressure_kpa
      - settle_max_mm
      - settle_rms_mm
      - projection_mm
      type: object
    ImplantShape:
      description: 'One implant: its volume, base width and projection (and its surface, when given as one).'
      properties:
        id:
          type: string
        profile:
          type: string
        projection_mm:
          format: double
          type: number
        volume_ml:
          format: double
          type: number
        width_mm:
          format: double
          type: number
      required:
      - id
      - profile
      - volume_ml
      - width_mm
      - projection_mm
      type: object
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
    IterationRecord:
      description: One Newton iteration in the solver log.
      properties:
        energy:
          description: Energy norm of the last correction relative to the first of the increment.
          format: double
          type: number
        iteration:
          format: uint
          minimum: 0
          type: integer
        line_search:
          description: Line-search factor used for the correction that led here.
          format: double
          type: number
        residual:
          description: Force residual norm relative to the first of the increment.
          format: double
          type: number
        residual_mn:
          description: Absolute force residual norm, mN.
          format: double
          type: number
        seconds:
          description: Seconds since the solve started.
          format: double
          type: number
        step:
          description: Increment number (1-based, counting accepted and rejected attempts).
          format: uint
          minimum: 0
          type: integer
        t:
          description: Pseudo-time targeted by the increment.
          format: double
          type: number
      required:
      - step
      - iteration
      - t
      - residual
      - residual_mn
      - energy
      - line_search
      - seconds
      type: object
    JobResult:
      description: |-
        The result document of a succeeded job (`GET /v1/jobs/{id}/result`, and `result.json` of
        `mammasim run`): the report of the job's kind, with the names of its curves and files.
      oneOf:
      - additionalProperties: false
        description: The result of a `static` job.
        properties:
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          cutbacks:
            format: uint
            minimum: 0
            type: integer
          element:
            type: string
          equations:
            format: uint
            minimum: 0
            type: integer
          factorization:
            $ref: '#/components/schemas/Factorization'
          increments:
            format: uint
            minimum: 0
            type: integer
          kind:
            const: static
            type: string
          landmarks:
            additionalProperties:
              $ref: '#/components/schemas/LandmarkResult'
            type: object
          log:
            items:
              $ref: '#/components/schemas/IterationRecord'
            type: array
          max_displacement_mm:
            format: double
            type: number
          max_von_mises_kpa:
            description: Largest element von Mises stress, kPa.
            format: double
            type: number
          min_jacobian:
            description: Smallest element volume ratio J (at the centroids); > 0 means nothing inverted.
            format: double
            type: number
          newton_iterations:
            format: uint
            minimum: 0
            type: integer
          nodes:
            format: uint
            minimum: 0
            type: integer
          plates:
            description: 'Each rigid plate: force on the body, nodes in contact, deepest penetration.'
            items:
              $ref: '#/components/schemas/PlateReport'
            type: array
          reactions_mn:
            additionalProperties:
              items:
                format: double
                type: number
              maxItems: 3
              minItems: 3
              type: array
            description: Reaction force (mN) on each constrained set.
            type: object
          status:
            type: string
          tets:
            format: uint
            minimum: 0
            type: integer
          timings:
            $ref: '#/components/schemas/Timings'
          wall_s:
            format: double
            type: number
          warnings:
            items:
              type: string
            type: array
        required:
        - kind
        - status
        - element
        - landmarks
        - max_displacement_mm
        - max_von_mises_kpa
        - newton_iterations
        - increments
        - cutbacks
        - equations
        - factorization
        - wall_s
        - timings
        - nodes
        - tets
        - reactions_mn
        - plates
        - min_jacobian
        - warnings
        - log
        - curves
        - artifacts
        type: object
      - additionalProperties: false
        description: The result of a `compression` job.
        properties:
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          budget_minutes:
            format: double
            type: number
          centroid_error:
            anyOf:
            - $ref: '#/components/schemas/CentroidError'
            - type: 'null'
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          estimate:
            $ref: '#/components/schemas/CostEstimate'
          kind:
            const: compression
            type: string
          lesion:
            $ref: '#/components/schemas/LesionReport'
            description: |-
              Centroid travel, volume and surface area of the lesion (volume and area 0 for the
              single-node model).
          lesion_elements:
            description: Tets that represent the lesion (its breast tets, or the embedded mesh's).
            format: uint
            minimum: 0
            type: integer
          lesion_model:
            type: string
          overlap:
            anyOf:
            - $ref: '#/components/schemas/Overlap'
            - type: 'null'
          plate_path:
            description: Each plate at each converged increment, in increment order (the `plate_force` curve).
            items:
              $ref: '#/components/schemas/PlateSample'
            type: array
          reference:
            anyOf:
            - $ref: '#/components/schemas/ReferenceComparison'
            - type: 'null'
            description: Nodal distance to the `reference` answer, when one is given.
          solve:
            $ref: '#/components/schemas/StaticReport'
            description: 'The breast solve: plates, reactions, smallest J, solver log and timings.'
          target_fit:
            anyOf:
            - $ref: '#/components/schemas/SurfaceFit'
            - type: 'null'
            description: Distance of the compressed breast surface to the target (closest-point loading).
          total_elements:
            description: 'All tets of the solve: breast plus embedded lesion.'
            format: uint
            minimum: 0
            type: integer
        required:
        - kind
        - lesion_model
        - lesion
        - lesion_elements
        - total_elements
        - centroid_error
        - overlap
        - target_fit
        - plate_path
        - reference
        - budget_minutes
        - estimate
        - solve
        - curves
        - artifacts
        type: object
      - description: The result of a `dynamic` job.
        oneOf:
        - properties:
            motion:
              const: walking
              type: string
            walking:
              $ref: '#/components/schemas/WalkingReport'
          required:
          - motion
          - walking
          type: object
        - $ref: '#/components/schemas/LeanReport'
          properties:
            motion:
              const: lean
              type: string
          required:
          - motion
          type: object
        properties:
          alpha:
            format: double
            type: number
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          kind:
            const: dynamic
            type: string
          nodes:
            format: uint
            minimum: 0
            type: integer
          tets:
            format: uint
            minimum: 0
            type: integer
          unload:
            $ref: '#/components/schemas/UnloadReport'
          wall_s:
            format: double
            type: number
          warnings:
            items:
              type: string
            type: array
        required:
        - kind
        - alpha
        - tets
        - nodes
        - unload
        - warnings
        - wall_s
        - curves
        - artifacts
        type: object
        unevaluatedProperties: false
      - additionalProperties: false
        description: The result of a `calibrate` job.
        properties:
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          best_alpha:
            format: double
            type: number
          best_alpha_by_objective:
            description: |-
              The refinement's best alpha under every objective (the paper's Eq. 19 is
              `nipple_distance`), whichever chose `best_alpha`.
            items:
              $ref: '#/components/schemas/ObjectiveBest'
            type: array
          best_from:
            description: The stage and objective that chose `best_alpha`, and why that objective.
            type: string
          best_materials:
            items:
              $ref: '#/components/schemas/CalibratedMaterial'
            type: array
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          drive_checks:
            description: |-
              The linearized drive effect against full re-simulations under re-noised drives (one
              per `uncertainty.drive_draws`).
            items:
              $ref: '#/components/schemas/DriveCheck'
            type: array
          experiment:
            $ref: '#/components/schemas/ExperimentSummary'
          gssm_steps:
            description: 'Table 2: the static search step by step.'
            items:
              $ref: '#/components/schemas/GssStep'
            type: array
          identifiable:
            description: |-
              False when the interval is wider than the refinement step or reaches the ends of the
              refined range.
            type:
            - boolean
            - 'null'
          kind:
            const: calibrate
            type: string
          method:
            $ref: '#/components/schemas/SearchMethod'
          noise:
            $ref: '#/components/schemas/NoiseEstimate'
            description: Marker noise estimated from the trace.
          objective:
            $ref: '#/components/schemas/Objective'
            description: The objective that chose `best_alpha`.
          refinement:
            description: 'Table 3: RMSE per alpha of the dynamic refinement.'
            items:
              $ref: '#/components/schemas/DynamicEvaluation'
            type: array
          refinement_interval:
            items:
              format: double
              type: number
            maxItems: 2
            minItems: 2
            type:
            - array
            - 'null'
          static_best_alpha:
            format: double
            type: number
          static_evaluations:
            items:
              $ref: '#/components/schemas/StaticEvaluation'
            type: array
          static_interval:
            items:
              format: double
              type: number
            maxItems: 2
            minItems: 2
            type: array
          timings:
            $ref: '#/components/schemas/CalibrationTimings'
          uncertainty:
            anyOf:
            - $ref: '#/components/schemas/Uncertainty'
            - type: 'null'
            description: |-
              The uncertainty of alpha under the chosen objective (none without a refinement of at
              least three points).
          uncertainty_by_objective:
            description: The uncertainty under every objective, from the same simulations.
            items:
              $ref: '#/components/schemas/Uncertainty'
            type: array
          walking:
            anyOf:
            - $ref: '#/components/schemas/WalkingReport'
            - type: 'null'
          warnings:
            items:
              type: string
            type: array
        required:
        - kind
        - experiment
        - method
        - gssm_steps
        - static_evaluations
        - static_interval
        - static_best_alpha
        - refinement_interval
        - refinement
        - best_alpha
        - best_from
        - best_alpha_by_objective
        - best_materials
        - objective
        - noise
        - uncertainty
        - identifiable
        - uncertainty_by_objective
        - drive_checks
        - timings
        - warnings
        - curves
        - artifacts
        type: object
      - additionalProperties: false
        description: The result of a `bra_fit` job.
        properties:
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          bust:
            $ref: '#/components/schemas/BustPoints'
          components:
            additionalProperties:
              $ref: '#/components/schemas/ComponentReport'
            description: Per component, by name.
            type: object
          cup_gap_mm:
            additionalProperties:
              format: double
              type: number
            description: |-
              Largest distance between a cup and the skin where the cup does not touch, mm, per
              cup.
            type: object
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          increments:
            format: uint
            minimum: 0
            type: integer
          kind:
            const: bra_fit
            type: string
          max_penetration_mm:
            description: |-
              The deepest a skin node sinks into the bra, mm: about `pressure / penalty`, less with
              the augmentation on (a node past a free edge of the bra, where the contact fades out
              by design, may sit deeper than its tolerance).
            format: double
            type: number
          max_pressure:
            $ref: '#/components/schemas/PeakPressure'
          motion:
            anyOf:
            - $ref: '#/components/schemas/BraMotionReport'
            - type: 'null'
            description: The bra in motion ([`walk_in_bra`]), when asked for.
          newton_iterations:
            format: uint
            minimum: 0
            type: integer
          nodes_in_contact:
            description: Skin nodes in contact.
            format: uint
            minimum: 0
            type: integer
          seconds:
            description: Wall-clock time of both solves, s.
            format: double
            type: number
          warnings:
            description: What the inputs' conversion noted (materials clamped, defaults assumed).
            items:
              type: string
            type: array
          wires:
            additionalProperties:
              $ref: '#/components/schemas/WireReport'
            description: Per wire (under-wires, gore), by name; empty without wires.
            type: object
          without_bra_newton_iterations:
            format: uint
            minimum: 0
            type: integer
        required:
        - kind
        - max_pressure
        - components
        - wires
        - bust
        - cup_gap_mm
        - nodes_in_contact
        - max_penetration_mm
        - newton_iterations
        - increments
        - without_bra_newton_iterations
        - seconds
        - warnings
        - motion
        - curves
        - artifacts
        type: object
      - additionalProperties: false
        description: The result of an `implant` job.
        properties:
          artifacts:
            description: The files of the result (`mammasim run` writes them to its output folder).
            items:
              type: string
            type: array
          curves:
            description: The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            items:
              type: string
            type: array
          implants:
            items:
              $ref: '#/components/schemas/ImplantResult'
            type: array
          inflation:
            anyOf:
            - $ref: '#/components/schemas/StaticReport'
            - type: 'null'
            description: The inflation of the pockets (Ω₁), when solid implants then settled in them.
          kind:
            const: implant
            type: string
          pockets:
            items:
              $ref: '#/components/schemas/PocketResult'
            type: array
          post_op:
            anyOf:
            - $ref: '#/components/schemas/PostOpReport'
            - type: 'null'
          solve:
            $ref: '#/components/schemas/StaticReport'
        required:
        - kind
        - pockets
        - solve
        - post_op
        - curves
        - artifacts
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
              displacement_tol: 0.0001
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
              displacement_tol: 0.0001
              drive_knot_s: null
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
                displacement_tol: 0.0001
                drive_knot_s: null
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
              objective: null
              parallel: 1
              ratio: 0.618
              refinement_interval: null
              refinement_step: 0.25
              static_only: false
              uncertainty:
                confidence: 0.95
                draws: 200
                drive_draws: 1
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
              displacement_tol: 0.0001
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
      - additionalProperties: false
        properties:
          budget_minutes:
            default: 30.0
            description: |-
              The clinical budget, minutes: a job whose estimate exceeds it is refused (422 with the
              estimate), and a run that exceeds it stops with the state it reached.
            format: double
            type: number
          fill:
            $ref: '#/components/schemas/FillSpec'
            default:
              layers: 0
              material:
                c10_kpa: 0.71
                d1_per_kpa: null
                density_kg_m3: 1000.0
                model: neo_hookean
                nu: 0.495
              type: solid
            description: |-
              What fills the pockets: solid implants set into them (seed 003, the default), a gel,
              or nothing (the pockets held open at the implants' volume).
          implants:
            description: One pocket per implant (at most one per breast is usual).
            items:
              $ref: '#/components/schemas/ImplantPocketSpec'
            type: array
          kind:
            const: implant
            type: string
          post_op:
            anyOf:
            - $ref: '#/components/schemas/PostOpSpec'
            - type: 'null'
            default: null
            description: The patient's surface after surgery, to measure the prediction against.
          subject:
            $ref: '#/components/schemas/StaticSpec'
        required:
        - kind
        - subject
        - implants
        type: object
    LandmarkDistance:
      description: One landmark predicted and measured after surgery.
      properties:
        distance_mm:
          format: double
          type: number
        measured_mm:
          description: The measured landmark moved into the model's frame, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        name:
          type: string
        predicted_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - name
      - predicted_mm
      - measured_mm
      - distance_mm
      type: object
    LandmarkResult:
      properties:
        displacement_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        distance_mm:
          format: double
          type: number
        final_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        initial_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - initial_mm
      - displacement_mm
      - final_mm
      - distance_mm
      type: object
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
    LeanReport:
      properties:
        dl_fem_pct:
          items:
            format: double
            type: number
          type: array
        experiment:
          anyOf:
          - $ref: '#/components/schemas/ProcessedLean'
          - type: 'null'
        factorizations:
          format: uint
          minimum: 0
          type: integer
        newton_iterations:
          format: uint
          minimum: 0
          type: integer
        nipple_distance_mm:
          items:
            format: double
            type: number
          type: array
        nipples:
          items:
            $ref: '#/components/schemas/NippleState'
          type: array
        solve_s:
          format: double
          type: number
        steps:
          format: uint
          minimum: 0
          type: integer
        theta_deg:
          items:
            format: double
            type: number
          type: array
        times_s:
          items:
            format: double
            type: number
          type: array
        timings:
          $ref: '#/components/schemas/Timings'
      required:
      - times_s
      - theta_deg
      - nipple_distance_mm
      - dl_fem_pct
      - experiment
      - nipples
      - steps
      - newton_iterations
      - factorizations
      - solve_s
      - timings
      type: object
    LesionReport:
      description: What happened to a lesion between two configurations (e.g. diagnostic and compressed).
      properties:
        centroid_after_mm:
          description: Volume-weighted centroid after, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        centroid_before_mm:
          description: Volume-weighted centroid before, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        displacement_magnitude_mm:
          description: Euclidean length of the centroid travel, mm.
          format: double
          type: number
        displacement_mm:
          description: Centroid travel `after - before`, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        surface_area_after_mm2:
          description: Boundary area after, mm^2.
          format: double
          type: number
        surface_area_before_mm2:
          description: Boundary area before, mm^2.
          format: double
          type: number
        volume_after_mm3:
          description: Volume after, mm^3.
          format: double
          type: number
        volume_before_mm3:
          description: Volume before, mm^3.
          format: double
          type: number
      required:
      - centroid_before_mm
      - centroid_after_mm
      - displacement_mm
      - displacement_magnitude_mm
      - volume_before_mm3
      - volume_after_mm3
      - surface_area_before_mm2
      - surface_area_after_mm2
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
          inline:
            $ref: '#/components/schemas/NativeMesh'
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
    NativeMesh:
      description: |-
        A volume mesh in mammasim's native JSON: coordinates in mm, indices 0-based, tets
        positively oriented or not (they are reoriented). Unknown keys are ignored.
      properties:
        facet_sets:
          additionalProperties:
            items:
              items:
                format: uint
                minimum: 0
                type: integer
              maxItems: 3
              minItems: 3
              type: array
            type: array
          default: {}
          description: Named sets of boundary faces, as node triples.
          type: object
        landmarks:
          additionalProperties:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          default: {}
          description: Named points, mm, that need not be nodes.
          type: object
        node_sets:
          additionalProperties:
            items:
              format: uint
              minimum: 0
              type: integer
            type: array
          default: {}
          description: Named node sets (a one-node set doubles as a landmark).
          type: object
        nodes:
          description: Node coordinates `[x, y, z]`, mm.
          items:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          type: array
        regions:
          default: null
          description: Region names (default `["tissue"]`).
          items:
            type: string
          type:
          - array
          - 'null'
        tet_region:
          default: null
          description: The region index of each tet; may be left out when there is one region.
          items:
            format: uint
            minimum: 0
            type: integer
          type:
          - array
          - 'null'
        tets:
          description: Tetrahedra as four node indices.
          items:
            items:
              format: uint
              minimum: 0
              type: integer
            maxItems: 4
            minItems: 4
            type: array
          type: array
      required:
      - nodes
      - tets
      type: object
    NippleState:
      description: Nipple positions and distance of one state.
      properties:
        distance_mm:
          format: double
          type: number
        left_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        right_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - left_mm
      - right_mm
      - distance_mm
      type: object
    NoiseEstimate:
      description: Marker noise estimated from the trace.
      properties:
        frames:
          format: uint
          minimum: 0
          type: integer
        method:
          type: string
        per_marker_mm:
          description: Per marker (second differences), mm.
          items:
            maxItems: 2
            minItems: 2
            prefixItems:
            - type: string
            - format: double
              type: number
            type: array
          type: array
        sigma_mm:
          description: Per coordinate and frame, mm (second differences, pooled over the markers).
          format: double
          type: number
        standing_sigma_mm:
          description: Standard deviation over the standing frames about their mean (includes sway), mm.
          format: double
          type:
          - number
          - 'null'
      required:
      - sigma_mm
      - method
      - per_marker_mm
      - standing_sigma_mm
      - frames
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
    ObjectiveBest:
      description: The best alpha of the refinement under one objective.
      properties:
        alpha:
          format: double
          type: number
        objective:
          $ref: '#/components/schemas/Objective'
        value:
          description: 'The objective''s value there (`nipple_distance`: percent; `trajectories`: mm).'
          format: double
          type: number
      required:
      - objective
      - alpha
      - value
      type: object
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
    Overlap:
      description: Overlap of a reference lesion `A` (e.g. the diagnostic one) and another lesion `B`.
      properties:
        cell_mm:
          description: Edge lengths of a sampling cell, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        dice:
          description: Dice coefficient `2 |A∩B| / (|A| + |B|)` from the sample counts (0..1).
          format: double
          type: number
        intersection_volume_mm3:
          description: Sampled `|A∩B|`, mm^3.
          format: double
          type: number
        options:
          $ref: '#/components/schemas/OverlapOptions'
          description: The resolutions used.
        other_volume_sampled_mm3:
          description: Sampled `|B|`, mm^3.
          format: double
          type: number
        overlap_area_mm2:
          description: Area of the boundary of `A` lying inside `B`, mm^2 (sampled).
          format: double
          type: number
        overlap_area_pct:
          description: |-
            `100 * overlap_area_mm2 / reference_area_mm2`, percent of the reference surface. (Seed
            002 reports 165 mm^2 = 45 % for surfaces of 310 and 353 mm^2, but 165/310 = 53 % and
            165/353 = 47 %, so its normalisation cannot be recovered; this one is stated exactly.)
          format: double
          type: number
        reference_area_mm2:
          description: Area of the boundary of `A`, mm^2.
          format: double
          type: number
        reference_volume_sampled_mm3:
          description: Sampled `|A|`, mm^3 (compare with [`LesionGeometry::volume`] to gauge the sampling error).
          format: double
          type: number
      required:
      - dice
      - intersection_volume_mm3
      - reference_volume_sampled_mm3
      - other_volume_sampled_mm3
      - reference_area_mm2
      - overlap_area_mm2
      - overlap_area_pct
      - options
      - cell_mm
      type: object
    OverlapOptions:
      description: Sampling resolutions of [`overlap`].
      properties:
        samples_per_axis:
          description: Volume samples along each axis of the union bounding box (cell centres).
          format: uint
          minimum: 0
          type: integer
        surface_subdivision:
          description: |-
            Each reference boundary triangle is split into `m^2` congruent sub-triangles (`m` per
            edge) and tested at their centroids.
          format: uint
          minimum: 0
          type: integer
      required:
      - samples_per_axis
      - surface_subdivision
      type: object
    PeakPressure:
      description: The largest skin pressure and where it is.
      properties:
        component:
          type: string
        node:
          description: Skin node and its deformed position, mm.
          format: uint
          minimum: 0
          type: integer
        position_mm:
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        pressure_kpa:
          format: double
          type: number
      required:
      - pressure_kpa
      - component
      - node
      - position_mm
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
          description: |-
            Element edge length, mm (5..=40 in a job: about 0.5 to 0.7 million tets at 5 mm,
            generated in about 3 s; a finer one is `mammasim phantom --edge-mm`, uploaded).
          format: double
          maximum: 40.0
          minimum: 5.0
          type: number
        ptosis:
          default: 0.3
          description: Ptosis 0..=1.
          format: double
          type: number
        rim_cells:
          default: null
          description: |-
            Cells along each side of the breast patch for a deliberately coarse mesh (4..=10;
            omit for the regular mesh, at least 10).
          format: uint
          maximum: 10
          minimum: 4
          type:
          - integer
          - 'null'
      type: object
    PlateReport:
      description: What one plate does at the end of the compression.
      properties:
        force_mn:
          description: Force of the plate on the breast, mN.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        max_penetration_mm:
          format: double
          type: number
        name:
          type: string
        nodes_in_contact:
          format: uint
          minimum: 0
          type: integer
        travel_mm:
          description: Plate travel at the end, mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - name
      - force_mn
      - nodes_in_contact
      - max_penetration_mm
      - travel_mm
      type: object
    PlateSample:
      description: |-
        One plate at one converged increment: how far it has moved and how hard it pushes (the
        force against travel curve of a compression).
      properties:
        force_n:
          description: Size of the plate's force on the breast, N.
          format: double
          type: number
        name:
          type: string
        nodes_in_contact:
          format: uint
          minimum: 0
          type: integer
        t:
          description: Load fraction of the increment (`1` at the full travel).
          format: double
          type: number
        travel_mm:
          description: Distance the plate has moved from its starting place, mm.
          format: double
          type: number
      required:
      - name
      - t
      - travel_mm
      - force_n
      - nodes_in_contact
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
        smoothing_mm:
          default: null
          description: |-
            Width of the smoothed penalty, mm: the stiffness ramps from 0 at contact to the
            penalty at this penetration (default 0: the sharp penalty, which converged in fewer
            iterations on the NiftySim breast than `h / 100` or a band either side of the plane).
          format: double
          type:
          - number
          - 'null'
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
    PocketResult:
      description: |-
        What one pocket reached: its pressure, its volume against the target, and the pressure
        against the volume on the way.
      properties:
        curve:
          items:
            $ref: '#/components/schemas/PressureVolume'
          type: array
        name:
          type: string
        pressure_kpa:
          description: The pressure that holds the implant's volume, kPa.
          format: double
          type: number
        split_nodes:
          description: Nodes copied to open the pocket.
          format: uint
          minimum: 0
          type: integer
        target_ml:
          format: double
          type: number
        volume_error:
          description: '`(volume - target) / target`.'
          format: double
          type: number
        volume_ml:
          format: double
          type: number
        wall_triangles:
          description: Wall triangles (both sides).
          format: uint
          minimum: 0
          type: integer
      required:
      - name
      - pressure_kpa
      - volume_ml
      - target_ml
      - volume_error
      - split_nodes
      - wall_triangles
      - curve
      type: object
    PostOpReport:
      description: |-
        The prediction against the patient's surface after surgery (seed 003 §2.5): the scan
        aligned on the chest wall, each breast's distance to it (Eq. 3) and the landmark table.
      properties:
        comparison:
          $ref: '#/components/schemas/SurfaceComparison'
        landmark_mean_mm:
          description: Mean and RMS of the landmark distances, mm.
          format: double
          type: number
        landmark_rms_mm:
          format: double
          type: number
        landmarks:
          items:
            $ref: '#/components/schemas/LandmarkDistance'
          type: array
      required:
      - comparison
      - landmarks
      - landmark_mean_mm
      - landmark_rms_mm
      type: object
    PostOpSpec:
      additionalProperties: false
      description: |-
        The patient after surgery (seed 003 §2.5): the scanned surface (STL, OBJ; any frame: it
        is aligned rigidly on the chest wall), landmarks measured on it in its frame, and the node
        set to align on (default: the skin off the breasts).
      properties:
        align_set:
          default: null
          type:
          - string
          - 'null'
        landmarks:
          additionalProperties:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          default: {}
          description: |-
            Measured landmarks by name, mm (seed 003's: left_nipple, right_nipple,
            upper_left_pole, upper_right_pole, lower_left_pole, lower_right_pole, medial_left,
            medial_right, axilar_left, axilar_right, sternum); each is compared with the subject's
            landmark of the same name.
          type: object
        surface:
          $ref: '#/components/schemas/SurfaceSource'
      required:
      - surface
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
    PressureVolume:
      description: A pocket at one converged increment.
      properties:
        pressure_kpa:
          format: double
          type: number
        t:
          description: Load fraction.
          format: double
          type: number
        volume_ml:
          format: double
          type: number
      required:
      - t
      - volume_ml
      - pressure_kpa
      type: object
    ProcessedLean:
      description: |-
        The processed lean trial (output of [`process_lean`]); all vectors have one entry per
        frame.
      properties:
        alpha_deg_s2:
          description: d²θ/dt² of the filtered angle (derivative of `omega_deg_s`).
          items:
            format: double
            type: number
          type: array
        dl_pct:
          description: ΔL of Eq. 5 per frame against `l0_mm`, percent.
          items:
            format: double
            type: number
          type: array
        filter_window:
          description: Moving-average window used (M of Eq. 18).
          format: uint
          minimum: 0
          type: integer
        gaps_filled:
          description: Number of marker-frames filled by interpolation (summed over the five markers).
          format: uint
          minimum: 0
          type: integer
        l0_mm:
          description: 'L0 of Eq. 5: mean filtered nipple distance over the initial standing phase.'
          format: double
          type: number
        nipple_distance_mm:
          description: Nipple distance smoothed by the same moving average as the angle.
          items:
            format: double
            type: number
          type: array
        nipple_distance_raw_mm:
          description: Nipple distance before filtering.
          items:
            format: double
            type: number
          type: array
        omega_deg_s:
          description: dθ/dt of the filtered angle.
          items:
            format: double
            type: number
          type: array
        standing_frames:
          description: Number of leading frames averaged for L0.
          format: uint
          minimum: 0
          type: integer
        theta_deg:
          description: '`theta_raw_deg` smoothed by the centred moving average (Eq. 18, window M).'
          items:
            format: double
            type: number
          type: array
        theta_raw_deg:
          description: Lean angle of Eqs. 3–4 from the (gap-filled) markers.
          items:
            format: double
            type: number
          type: array
        times:
          items:
            format: double
            type: number
          type: array
      required:
      - times
      - theta_raw_deg
      - theta_deg
      - omega_deg_s
      - alpha_deg_s2
      - nipple_distance_raw_mm
      - nipple_distance_mm
      - l0_mm
      - standing_frames
      - dl_pct
      - gaps_filled
      - filter_window
      type: object
    ReferenceComparison:
      description: The compressed breast against another answer on the same mesh (a peer solver's).
      properties:
        max_mm:
          format: double
          type: number
        max_node:
          format: uint
          minimum: 0
          type: integer
        mean_offset_mm:
          description: 'Mean of the difference, mm: a rigid offset between the two answers shows here.'
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        nodes:
          format: uint
          minimum: 0
          type: integer
        rms_axis_mm:
          description: RMS of each component of the difference (this solve minus the reference), mm.
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
        rms_mm:
          format: double
          type: number
      required:
      - nodes
      - rms_mm
      - max_mm
      - max_node
      - rms_axis_mm
      - mean_offset_mm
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
    RelativeRmse:
      description: Relative RMSE between experiment and simulation (§3.3, Eq. 19), in percent.
      properties:
        eq19_pct:
          description: |-
            Eq. 19 as written: (1/n) √(Σ e_i²) × 100 — the 1/n is outside the root, so this is
            `root_mean_square_pct / √n` (≈ 1/20.8 of it for the paper's n = 432).
          format: double
          type: number
        points_excluded:
          description: Points left out because |exp_i| < `exclude_below` (or exp_i = 0).
          format: uint
          minimum: 0
          type: integer
        points_used:
          description: 'n: points entering the sums.'
          format: uint
          minimum: 0
          type: integer
        root_mean_square_pct:
          description: The usual root mean square, √(Σ e_i² / n) × 100.
          format: double
          type: number
      required:
      - eq19_pct
      - root_mean_square_pct
      - points_used
      - points_excluded
      type: object
    RigidMotion:
      description: A rigid motion `x ↦ R x + t`.
      properties:
        rotation:
          description: '`R`, row by row.'
          items:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          maxItems: 3
          minItems: 3
          type: array
        translation_mm:
          description: '`t`, mm.'
          items:
            format: double
            type: number
          maxItems: 3
          minItems: 3
          type: array
      required:
      - rotation
      - translation_mm
      type: object
    SearchMethod:
      oneOf:
      - const: golden_section
        description: The paper's golden-section search (ratio 0.618, one point reused per step).
        type: string
      - const: brent
        description: Brent's method (parabolic steps with a golden-section safeguard), to `epsilon`.
        type: string
    SkinPolynomial:
      additionalProperties: false
      description: |-
        The N = 2 polynomial of an incompressible skin sheet, kPa (seed 003: C10 31, C01 30,
        C11 22.5, C20 50, C02 60 Pa).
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
      required:
      - c10_kpa
      type: object
    SkinSpec:
      additionalProperties: false
      description: |-
        `{"surface": "skin", "thickness_mm": 1.0, "young_kpa": 650, "poisson": 0.3}`: a
        St. Venant–Kirchhoff membrane on the facet set `surface` (default `skin`), sharing its
        nodes (no bending stiffness); or with `"polynomial_kpa": {"c10_kpa": 0.031, "c01_kpa":
        0.030, "c11_kpa": 0.0225, "c20_kpa": 0.050, "c02_kpa": 0.060}` in place of `young_kpa` and
        `poisson`, an incompressible hyperelastic sheet with the N = 2 polynomial (seed 003's skin).
      properties:
        poisson:
          format: double
          type:
          - number
          - 'null'
        polynomial_kpa:
          anyOf:
          - $ref: '#/components/schemas/SkinPolynomial'
          - type: 'null'
        surface:
          default: skin
          type: string
        thickness_mm:
          format: double
          type: number
        young_kpa:
          format: double
          type:
          - number
          - 'null'
      required:
      - thickness_mm
      type: object
    SolverSpec:
      additionalProperties: false
      description: |-
        The `solver` section: every knob of the static solver but `steps` (which sits at the top
        of the spec). Each one's default, unit and when it matters are the solver's table
        ([`mammasim_fe::solver::KNOBS`], rendered in README.md); the defaults come from
        [`StaticOptions::default`] and nowhere else.
      properties:
        displacement_tol:
          default: 0.0001
          format: double
          type: number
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
    StaticEvaluation:
      description: One static evaluation (a row behind Table 2).
      properties:
        alpha:
          format: double
          type: number
        dl_fem_pct:
          format: double
          type: number
        l0_mm:
          format: double
          type: number
        le_mm:
          format: double
          type: number
        objective:
          description: Eq. 6 (signed); the search minimises its magnitude.
          format: double
          type: number
        unload:
          $ref: '#/components/schemas/UnloadReport'
        wall_s:
          format: double
          type: number
      required:
      - alpha
      - objective
      - dl_fem_pct
      - l0_mm
      - le_mm
      - unload
      - wall_s
      type: object
    StaticReport:
      description: The result document of a `static` job (`result.json`).
      properties:
        cutbacks:
          format: uint
          minimum: 0
          type: integer
        element:
          type: string
        equations:
          format: uint
          minimum: 0
          type: integer
        factorization:
          $ref: '#/components/schemas/Factorization'
        increments:
          format: uint
          minimum: 0
          type: integer
        landmarks:
          additionalProperties:
            $ref: '#/components/schemas/LandmarkResult'
          type: object
        log:
          items:
            $ref: '#/components/schemas/IterationRecord'
          type: array
        max_displacement_mm:
          format: double
          type: number
        max_von_mises_kpa:
          description: Largest element von Mises stress, kPa.
          format: double
          type: number
        min_jacobian:
          description: Smallest element volume ratio J (at the centroids); > 0 means nothing inverted.
          format: double
          type: number
        newton_iterations:
          format: uint
          minimum: 0
          type: integer
        nodes:
          format: uint
          minimum: 0
          type: integer
        plates:
          description: 'Each rigid plate: force on the body, nodes in contact, deepest penetration.'
          items:
            $ref: '#/components/schemas/PlateReport'
          type: array
        reactions_mn:
          additionalProperties:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          description: Reaction force (mN) on each constrained set.
          type: object
        status:
          type: string
        tets:
          format: uint
          minimum: 0
          type: integer
        timings:
          $ref: '#/components/schemas/Timings'
        wall_s:
          format: double
          type: number
        warnings:
          items:
            type: string
          type: array
      required:
      - status
      - element
      - landmarks
      - max_displacement_mm
      - max_von_mises_kpa
      - newton_iterations
      - increments
      - cutbacks
      - equations
      - factorization
      - wall_s
      - timings
      - nodes
      - tets
      - reactions_mn
      - plates
      - min_jacobian
      - warnings
      - log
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
            displacement_tol: 0.0001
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
    SurfaceComparison:
      description: The predicted surface against the scan, after alignment.
      properties:
        alignment:
          $ref: '#/components/schemas/Alignment'
        groups:
          description: Each group, then all of them together (`"both"`).
          items:
            $ref: '#/components/schemas/GroupDistance'
          type: array
      required:
      - alignment
      - groups
      type: object
    SurfaceFit:
      description: Distance statistics of surface nodes to the target surface, mm.
      properties:
        max_mm:
          format: double
          type: number
        max_node:
          description: The node at `max_mm` (the first such); `None` when there are no nodes.
          format: uint
          minimum: 0
          type:
          - integer
          - 'null'
        mean_mm:
          format: double
          type: number
        n:
          description: Number of nodes measured.
          format: uint
          minimum: 0
          type: integer
        rms_mm:
          format: double
          type: number
      required:
      - rms_mm
      - max_mm
      - max_node
      - mean_mm
      - n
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
          factorize again when GMRES needs more than half its budget
          ([`krylov_refresh`](super::rules::krylov_refresh)) or fails.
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
    Timings:
      description: Where the time of a solve went.
      properties:
        assembly_s:
          format: double
          type: number
        factorization_s:
          format: double
          type: number
        factorizations:
          description: Numeric factorizations.
          format: uint
          minimum: 0
          type: integer
        krylov_iterations:
          description: GMRES iterations (matrix products) under the lagged tangent.
          format: uint
          minimum: 0
          type: integer
        solve_s:
          description: Triangular solves, and GMRES under the lagged tangent.
          format: double
          type: number
        total_s:
          format: double
          type: number
      required:
      - assembly_s
      - factorization_s
      - solve_s
      - total_s
      - factorizations
      - krylov_iterations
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
    Uncertainty:
      description: The uncertainty of alpha under one objective.
      properties:
        alpha_fit:
          description: Minimiser of the interpolated objective (continuous alpha).
          format: double
          type: number
        alpha_hat:
          description: 'The estimate: `alpha_fit` less the bootstrap''s `bias`.'
          format: double
          type: number
        at_bounds_fraction:
          description: Fraction of refits at either end of the refined range.
          format: double
          type: number
        bias:
          description: |-
            Mean offset of the bootstrap refits from `alpha_fit`: the fit's own bias under this
            noise.
          format: double
          type: number
        confidence:
          format: double
          type: number
        curve_noise:
          description: RMS over the compared points of the noise on the measured curve (bootstrap mean).
          format: double
          type: number
        draws:
          format: uint
          minimum: 0
          type: integer
        identifiable:
          type: boolean
        interval:
          description: |-
            Confidence interval of alpha: symmetric about `alpha_hat`, half as wide as the longer
            tail of the refits' central `confidence` range, widened by `misfit_ratio`.
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
        misfit_ratio:
          description: |-
            `objective_at_best / objective_noise_floor`, at least 1: how far the best fit misses by
            more than noise (model-form error); `interval` and `std` are widened by it.
          format: double
          type: number
        objective:
          $ref: '#/components/schemas/Objective'
        objective_at_best:
          description: Objective at `alpha_fit`.
          format: double
          type: number
        objective_noise_floor:
          description: |-
            Objective value an exact model would score against noisy data (bootstrap mean): the
            noise floor of the objective-vs-alpha table.
          format: double
          type: number
        reason:
          description: Why not, when not.
          type:
          - string
          - 'null'
        sensitivity_per_alpha:
          description: RMS over the compared points of d(curve)/d(alpha) at `alpha_fit` (unit per unit alpha).
          format: double
          type: number
        std:
          description: Standard deviation of the refitted alphas, widened by `misfit_ratio`.
          format: double
          type: number
        unit:
          type: string
      required:
      - objective
      - unit
      - alpha_hat
      - alpha_fit
      - bias
      - objective_at_best
      - sensitivity_per_alpha
      - curve_noise
      - objective_noise_floor
      - misfit_ratio
      - confidence
      - interval
      - std
      - draws
      - at_bounds_fraction
      - identifiable
      - reason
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
          default: 1
          description: |-
            Re-simulations at the best alpha under re-noised drives that check the linearized
            drive-noise effect every draw carries (0: unchecked; the effect costs no simulation).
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
    UnloadReport:
      description: What the unloading did (reported with every calibration evaluation).
      properties:
        difference_mm:
          description: Largest nodal distance between the two unloaded shapes, mm.
          format: double
          type:
          - number
          - 'null'
        exact_iterations:
          description: Fixed-point iterations of the exact inverse.
          format: uint
          minimum: 0
          type: integer
        exact_mismatch_mm:
          description: Largest nodal mismatch after the exact inverse, mm.
          format: double
          type:
          - number
          - 'null'
        history_mm:
          description: Mismatch after each exact iteration, mm.
          items:
            format: double
            type: number
          type: array
        inverse_gravity_mismatch_mm:
          description: Largest nodal distance between the re-loaded inverse-gravity shape and the scan, mm.
          format: double
          type:
          - number
          - 'null'
        max_unloading_mm:
          description: Largest displacement from the scan to the unloaded shape, mm.
          format: double
          type: number
        method:
          $ref: '#/components/schemas/UnloadMethod'
        static_solves:
          format: uint
          minimum: 0
          type: integer
        wall_s:
          format: double
          type: number
      required:
      - method
      - inverse_gravity_mismatch_mm
      - exact_mismatch_mm
      - exact_iterations
      - history_mm
      - difference_mm
      - max_unloading_mm
      - static_solves
      - wall_s
      type: object
    WalkingReport:
      properties:
        clavicle_displacement_mm:
          description: Filtered clavicle displacement driving the torso, mm.
          items:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          type: array
        newton_iterations:
          format: uint
          minimum: 0
          type: integer
        nipple_exp_displacement_mm:
          description: Measured nipple displacement (from its first frame), mm.
          items:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          type:
          - array
          - 'null'
        nipple_fem_displacement_mm:
          description: Predicted nipple displacement (from its initial position), mm.
          items:
            items:
              format: double
              type: number
            maxItems: 3
            minItems: 3
            type: array
          type: array
        peak_kinetic_energy_uj:
          description: |-
            Peak kinetic energy over the first and over the second half of the motion, uJ (mN
            mm): under a steady gait the second is not above the first when the time stepping is
            stable.
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type: array
        relative_rms:
          anyOf:
          - $ref: '#/components/schemas/DirectionRmse'
          - type: 'null'
          description: |-
            Seed 001's Eq. 1 per direction (the error relative to the measured displacement,
            sample by sample; see [`relative_rms_pct`]), when the trace has the nipple.
        rmse:
          anyOf:
          - $ref: '#/components/schemas/DirectionRmse'
          - type: 'null'
        steps:
          format: uint
          minimum: 0
          type: integer
        times:
          items:
            format: double
            type: number
          type: array
        wall_s:
          format: double
          type: number
      required:
      - times
      - clavicle_displacement_mm
      - nipple_fem_displacement_mm
      - nipple_exp_displacement_mm
      - rmse
      - relative_rms
      - peak_kinetic_energy_uj
      - steps
      - newton_iterations
      - wall_s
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
    WireReport:
      description: One wire's numbers (section forces at element middles).
      properties:
        max_compression_n:
          format: double
          type: number
        max_moment_n_mm:
          description: Largest bending moment, N mm.
          format: double
          type: number
        max_tension_n:
          description: Largest axial force, N (tension positive) and largest compression, N.
          format: double
          type: number
      required:
      - max_tension_n
      - max_compression_n
      - max_moment_n_mm
      type: object
