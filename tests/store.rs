//! The store on each engine (SQLite and PostgreSQL, one body per test run on both): the
//! queue's order, its leases and their fences, idempotency, cancellation, artifacts and the
//! uploads, called directly rather than through HTTP.

mod common;

use common::{Engine, TempDir};
use mammasim::store::{Lease, NewChild, NewJob, Store, StoreError};

on_each_engine!(
    claims_follow_priority_then_age_and_each_job_goes_to_one_claimer,
    a_lost_lease_fences_out_its_old_owner,
    expired_leases_are_requeued_then_failed_after_max_attempts,
    idempotency_keys_return_the_first_job_or_conflict,
    cancellation_of_queued_and_running_jobs,
    artifacts_meshes_and_traces_round_trip,
    pages_are_newest_first_and_filtered,
    child_tasks_are_inserted_once_claimed_first_and_cancelled_with_their_parent,
);

/// A fresh store of `engine` (the folder holds SQLite's file; keep it alive with the store).
async fn store(engine: Engine) -> (Store, TempDir) {
    let dir = TempDir::new("store");
    let store = match engine.fresh_database_url().await {
        Some(url) => Store::connect(&url).await,
        None => Store::open(&dir.join("mammasim.db")).await,
    }
    .expect("the store opens");
    (store.with_reserve(0), dir)
}

fn job<'a>(tenant: &'a str, priority: i64, key: Option<&'a str>, hash: &'a str) -> NewJob<'a> {
    NewJob {
        tenant,
        kind: "static",
        spec: "{}",
        plan: None,
        priority,
        idempotency_key: key,
        request_hash: hash,
    }
}

async fn claims_follow_priority_then_age_and_each_job_goes_to_one_claimer(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let mut ids = Vec::new();
    for p in [0, 5, 0, 5] {
        ids.push(store.insert_job(job("t", p, None, "h")).await.unwrap().0.id);
        // distinct creation times
        tokio::time::sleep(std::time::Duration::from_millis(3)).await;
    }
    // higher priority first, then the older
    let order = [
        ids[1].clone(),
        ids[3].clone(),
        ids[0].clone(),
        ids[2].clone(),
    ];
    let first = store.claim("w1", 60_000).await.unwrap().unwrap();
    assert_eq!(first.id, order[0]);
    assert_eq!((first.status.as_str(), first.attempts), ("running", 1));
    // three claimers at once take the other three, each a different one
    let (a, b, c) = tokio::join!(
        store.claim("w2", 60_000),
        store.claim("w3", 60_000),
        store.claim("w4", 60_000)
    );
    let mut got: Vec<String> = [a, b, c]
        .into_iter()
        .map(|r| r.unwrap().expect("a job for each claimer").id)
        .collect();
    got.sort();
    let mut rest = order[1..].to_vec();
    rest.sort();
    assert_eq!(got, rest);
    assert!(store.claim("w5", 60_000).await.unwrap().is_none());
    let counts = store.counts().await.unwrap();
    assert_eq!(counts, vec![("running".to_string(), 4)]);
}

async fn a_lost_lease_fences_out_its_old_owner(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let id = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    let j = store.claim("old", 1).await.unwrap().unwrap();
    tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    assert_eq!(store.recover_expired().await.unwrap(), (1, 0));
    let k = store.claim("new", 60_000).await.unwrap().unwrap();
    assert_eq!((k.id.as_str(), k.attempts), (id.as_str(), 2));
    // the old owner's heartbeat and result are refused; the new owner's are taken
    let old = store.heartbeat(&id, "old", j.attempts, 60_000, None).await;
    assert_eq!(old.unwrap(), Lease::Lost);
    let wrote = store
        .finish(
            &id,
            "old",
            j.attempts,
            "succeeded",
            Some("{\"by\":\"old\"}"),
            None,
            &[],
        )
        .await
        .unwrap();
    assert!(!wrote);
    let beat = store
        .heartbeat(&id, "new", k.attempts, 60_000, Some("{\"percent\": 40.0}"))
        .await
        .unwrap();
    assert_eq!(
        beat,
        Lease::Held {
            cancel_requested: false
        }
    );
    assert!(store
        .finish(
            &id,
            "new",
            k.attempts,
            "succeeded",
            Some("{\"by\":\"new\"}"),
            None,
            &[]
        )
        .await
        .unwrap());
    let row = store.get_job("t", &id).await.unwrap().unwrap();
    assert_eq!(row.status, "succeeded");
    assert_eq!(row.result.as_deref(), Some("{\"by\":\"new\"}"));
    assert_eq!(row.progress.unwrap()["percent"], 100.0);
    assert!(row.finished_at_ms.unwrap() >= row.started_at_ms.unwrap());
    let (seconds, n) = store.solve_seconds().await.unwrap();
    assert_eq!(n, 1);
    assert!(seconds >= 0.0);
}

async fn expired_leases_are_requeued_then_failed_after_max_attempts(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let id = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    for attempt in 1..=3 {
        let j = store.claim("w", 1).await.unwrap().unwrap();
        assert_eq!(j.attempts, attempt);
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        let (requeued, failed) = store.recover_expired().await.unwrap();
        assert_eq!(
            (requeued, failed),
            if attempt < 3 { (1, 0) } else { (0, 1) }
        );
    }
    let row = store.get_job("t", &id).await.unwrap().unwrap();
    assert_eq!(row.status, "failed");
    assert_eq!(row.error.unwrap()["title"], "worker lost");
    // a live lease is left alone, and a released job does not burn an attempt
    let id = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    let j = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(store.recover_expired().await.unwrap(), (0, 0));
    assert!(store.release(&id, "w", j.attempts).await.unwrap());
    let row = store.get_job("t", &id).await.unwrap().unwrap();
    assert_eq!((row.status.as_str(), row.attempts), ("queued", 0));
}

async fn idempotency_keys_return_the_first_job_or_conflict(engine: Engine) {
    let (store, _dir) = store(engine).await;
    // the same key sent by several clients at once makes one job
    let tries = futures_join(&store, 6).await;
    let firsts: Vec<_> = tries.iter().filter(|(_, new)| *new).collect();
    assert_eq!(firsts.len(), 1, "one insert wins");
    assert!(tries.iter().all(|(row, _)| row.id == firsts[0].0.id));
    let other = store.insert_job(job("t", 0, Some("k"), "other")).await;
    assert!(matches!(other, Err(StoreError::IdempotencyConflict)));
    // another tenant's key of the same name is its own
    let (b, new) = store.insert_job(job("u", 0, Some("k"), "h")).await.unwrap();
    assert!(new);
    assert_ne!(b.id, firsts[0].0.id);
}

async fn futures_join(store: &Store, n: usize) -> Vec<(mammasim::store::JobRow, bool)> {
    let mut set = tokio::task::JoinSet::new();
    for _ in 0..n {
        let store = store.clone();
        set.spawn(async move { store.insert_job(job("t", 0, Some("k"), "h")).await });
    }
    let mut out = Vec::new();
    while let Some(r) = set.join_next().await {
        out.push(r.unwrap().unwrap());
    }
    out
}

async fn cancellation_of_queued_and_running_jobs(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let queued = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    let row = store.request_cancel("t", &queued).await.unwrap().unwrap();
    assert_eq!(row.status, "cancelled");
    assert!(store.claim("w", 60_000).await.unwrap().is_none());
    let running = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    let j = store.claim("w", 60_000).await.unwrap().unwrap();
    // another tenant cannot cancel it
    assert!(store.request_cancel("u", &running).await.unwrap().is_none());
    let row = store.request_cancel("t", &running).await.unwrap().unwrap();
    assert_eq!(row.status, "running");
    assert!(row.cancel_requested);
    let beat = store
        .heartbeat(&running, "w", j.attempts, 60_000, None)
        .await
        .unwrap();
    assert_eq!(
        beat,
        Lease::Held {
            cancel_requested: true
        }
    );
}

async fn artifacts_meshes_and_traces_round_trip(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let id = store.insert_job(job("t", 0, None, "h")).await.unwrap().0.id;
    let j = store.claim("w", 60_000).await.unwrap().unwrap();
    let big: Vec<u8> = (0..200_000u32)
        .flat_map(|i| (i % 251).to_le_bytes())
        .collect();
    let artifacts = [mammasim::jobs::Artifact {
        name: "deformed.vtu",
        media_type: "model/vnd.vtu+xml",
        bytes: big.clone(),
    }];
    assert!(store
        .finish(
            &id,
            "w",
            j.attempts,
            "succeeded",
            Some("{}"),
            None,
            &artifacts
        )
        .await
        .unwrap());
    let (media, bytes) = store
        .job_blob("t", &id, "deformed.vtu")
        .await
        .unwrap()
        .unwrap();
    assert_eq!((media.as_str(), bytes == big), ("model/vnd.vtu+xml", true));
    assert!(store
        .job_blob("u", &id, "deformed.vtu")
        .await
        .unwrap()
        .is_none());

    let mesh = mammasim::fe::mesh::generate::box_mesh(1.0, 2.0, 3.0, [2, 1, 1]);
    let data = mammasim::store::encode_mesh(&mesh).unwrap();
    let info = serde_json::json!({"name": "box"});
    let mesh_id = store
        .insert_mesh(
            "t",
            Some("box"),
            "json",
            (mesh.n_nodes(), mesh.n_tets()),
            &info,
            &data,
        )
        .await
        .unwrap();
    let back = store.load_mesh_data("t", &mesh_id).await.unwrap().unwrap();
    assert_eq!(mammasim::store::decode_mesh(&back).unwrap().tets, mesh.tets);
    assert!(store.load_mesh_data("u", &mesh_id).await.unwrap().is_none());
    let info2 = serde_json::json!({"name": "box", "checked": true});
    store.set_mesh_info("t", &mesh_id, &info2).await.unwrap();
    assert_eq!(store.mesh_info("t", &mesh_id).await.unwrap(), Some(info2));
    assert_eq!(store.list_meshes("t", 10).await.unwrap().len(), 1);

    let trace_info = serde_json::json!({"id": "tr1"});
    let csv = mammasim::store::deflate(b"time,a_x\n0,1\n").unwrap();
    store
        .insert_trace("t", "tr1", &trace_info, &csv)
        .await
        .unwrap();
    assert_eq!(store.load_trace_data("t", "tr1").await.unwrap(), Some(csv));
    assert_eq!(
        store.trace_infos("t", Some("tr1")).await.unwrap(),
        vec![trace_info.clone()]
    );
    assert_eq!(store.trace_infos("t", None).await.unwrap().len(), 1);
    assert!(store.trace_infos("u", None).await.unwrap().is_empty());
    store.ping().await.unwrap();
}

async fn pages_are_newest_first_and_filtered(engine: Engine) {
    let (store, _dir) = store(engine).await;
    let mut ids = Vec::new();
    for _ in 0..5 {
        ids.push(store.insert_job(job("t", 0, None, "h")).await.unwrap().0);
    }
    let page = store.list_jobs("t", None, 2, None).await.unwrap();
    assert_eq!(
        page.iter().map(|j| &j.id).collect::<Vec<_>>(),
        [&ids[4].id, &ids[3].id]
    );
    let next = store
        .list_jobs("t", None, 2, Some(page[1].rowid))
        .await
        .unwrap();
    assert_eq!(
        next.iter().map(|j| &j.id).collect::<Vec<_>>(),
        [&ids[2].id, &ids[1].id]
    );
    store.claim("w", 60_000).await.unwrap().unwrap();
    let running = store
        .list_jobs("t", Some("running"), 10, None)
        .await
        .unwrap();
    assert_eq!(running.len(), 1);
    assert_eq!(running[0].id, ids[0].id);
    assert!(store
        .list_jobs("u", None, 10, None)
        .await
        .unwrap()
        .is_empty());
}

async fn child_tasks_are_inserted_once_claimed_first_and_cancelled_with_their_parent(
    engine: Engine,
) {
    let (store, _dir) = store(engine).await;
    let parent = store.insert_job(job("t", 0, None, "h")).await.unwrap().0;
    let other = store.insert_job(job("t", 0, None, "h")).await.unwrap().0;
    let p = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(p.id, parent.id);
    let kids = [
        NewChild {
            key: "dynamic/7",
            spec: "{\"alpha\": 7}",
        },
        NewChild {
            key: "dynamic/8",
            spec: "{\"alpha\": 8}",
        },
    ];
    assert!(store
        .insert_children(&p, "w", p.attempts, &kids)
        .await
        .unwrap());
    // a parent run again inserts nothing twice; a worker that lost the lease inserts nothing
    assert!(store
        .insert_children(&p, "w", p.attempts, &kids)
        .await
        .unwrap());
    assert!(!store
        .insert_children(&p, "x", p.attempts, &kids)
        .await
        .unwrap());
    let children = store.children(&parent.id).await.unwrap();
    assert_eq!(children.len(), 2);
    assert_eq!(children[0].key, "dynamic/7");
    // children are not in the tenant's list, and go before the older queued job
    assert_eq!(store.list_jobs("t", None, 10, None).await.unwrap().len(), 2);
    let c = store.claim("v", 60_000).await.unwrap().unwrap();
    assert_eq!(c.parent_id.as_deref(), Some(parent.id.as_str()));
    assert_eq!(c.kind, "evaluation");
    // the parent's worker claims its own remaining child
    let d = store
        .claim_child(&parent.id, "w", 60_000)
        .await
        .unwrap()
        .unwrap();
    assert_ne!(c.id, d.id);
    assert!(store
        .claim_child(&parent.id, "w", 60_000)
        .await
        .unwrap()
        .is_none());
    assert!(store
        .finish(&d.id, "w", d.attempts, "succeeded", Some("{}"), None, &[])
        .await
        .unwrap());
    // a blob stored before the parent finishes, fenced on its lease
    let blob = mammasim::jobs::Artifact::new("lean.json", "application/json", b"{}".to_vec());
    assert!(store
        .put_blob(&parent.id, "w", p.attempts, &blob)
        .await
        .unwrap());
    assert!(!store
        .put_blob(&parent.id, "x", p.attempts, &blob)
        .await
        .unwrap());
    assert!(store
        .job_blob("t", &parent.id, "lean.json")
        .await
        .unwrap()
        .is_some());
    // cancelling the parent flags its running child
    store.request_cancel("t", &parent.id).await.unwrap();
    let beat = store
        .heartbeat(&c.id, "v", c.attempts, 60_000, None)
        .await
        .unwrap();
    assert_eq!(
        beat,
        Lease::Held {
            cancel_requested: true
        }
    );
    let rows = store.children(&parent.id).await.unwrap();
    let status = |k: &str| rows.iter().find(|r| r.key == k).unwrap().status.clone();
    assert_eq!(
        (status("dynamic/7"), status("dynamic/8")),
        ("running".into(), "succeeded".into())
    );
    // the unrelated job is still queued
    assert_eq!(
        store.get_job("t", &other.id).await.unwrap().unwrap().status,
        "queued"
    );
}
