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
      responses:
        "202":
          description: committed to the store and queued; Location names the job
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
          links:
            status: {operationId: getJob, parameters: {id: "$response.body#/id"}}
            result: {operationId: getJobResult, parameters: {id: "$response.body#/id"}}
            cancel: {operationId: cancelJob, parameters: {id: "$response.body#/id"}}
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
      summary: Server-sent events (progress with step, iteration, residual, percent, eta_s; then finished)
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: "events `progress` and `finished`, data as JSON", content: {text/event-stream: {}}}
        "404": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/mesh:
    get:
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
    JobSpec:
      type: object
      required: [kind]
      description: "An experiment definition; see README and examples/ (kind: static, dynamic, calibrate, compression, bra_fit)."
      properties:
        kind: {enum: [static, dynamic, calibrate, compression, bra_fit]}
