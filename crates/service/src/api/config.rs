//! Service configuration: defaults, then `config/default.toml` (or the file given), then
//! `MAMMASIM_*` environment variables, then command-line flags (applied by the caller).

use figment::providers::{Env, Format, Serialized, Toml};
use figment::Figment;
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ApiKey {
    pub key: String,
    pub tenant: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub bind: SocketAddr,
    pub data_dir: PathBuf,
    /// The store: `postgres://...` for a shared PostgreSQL server, `sqlite://FILE`, or none
    /// for the embedded SQLite file in `data_dir`.
    #[serde(default)]
    pub database_url: Option<String>,
    /// 0: the number of cores.
    pub workers: usize,
    /// Threads of each worker's solves; 0: the cores shared out among the workers (one
    /// worker: all of them), so that side-by-side jobs do not oversubscribe the cores.
    #[serde(default)]
    pub job_threads: usize,
    pub job_body_limit_mib: usize,
    pub upload_body_limit_mib: usize,
    pub shutdown_grace_s: u64,
    /// Seconds a worker's claim on a job lasts without a heartbeat: a worker that died
    /// (SIGKILL, a lost host) has its job taken over this long after its last heartbeat.
    #[serde(default = "default_lease_s")]
    pub lease_s: f64,
    /// Free space on the data folder's filesystem kept for running jobs' results, MiB.
    pub store_reserve_mib: u64,
    /// "text" or "json".
    pub log_format: String,
    #[serde(default)]
    pub api_keys: Vec<ApiKey>,
}

fn default_lease_s() -> f64 {
    crate::job_observer::LEASE_MS as f64 / 1000.0
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            data_dir: PathBuf::from("data"),
            database_url: None,
            workers: 0,
            job_threads: 0,
            job_body_limit_mib: 64,
            upload_body_limit_mib: 256,
            shutdown_grace_s: 30,
            lease_s: default_lease_s(),
            store_reserve_mib: crate::store::STORE_RESERVE_BYTES >> 20,
            log_format: "text".into(),
            api_keys: Vec::new(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("configuration: {0}")]
    Figment(#[from] Box<figment::Error>),
    #[error("configuration {field}: {message}")]
    Invalid {
        field: &'static str,
        message: String,
    },
}

impl Settings {
    /// Defaults, the TOML file (if it exists), then `MAMMASIM_*` variables.
    pub fn load(file: &Path) -> Result<Self, ConfigError> {
        let s: Settings = Figment::from(Serialized::defaults(Settings::default()))
            .merge(Toml::file(file))
            .merge(Env::prefixed("MAMMASIM_"))
            .extract()
            .map_err(Box::new)?;
        s.check()?;
        Ok(s)
    }

    pub fn check(&self) -> Result<(), ConfigError> {
        if !["text", "json"].contains(&self.log_format.as_str()) {
            return Err(ConfigError::Invalid {
                field: "log_format",
                message: format!("'{}' is neither text nor json", self.log_format),
            });
        }
        if self.api_keys.is_empty() && !self.bind.ip().is_loopback() {
            return Err(ConfigError::Invalid {
                field: "bind",
                message: format!(
                    "{} is not a loopback address and no api_keys are configured",
                    self.bind
                ),
            });
        }
        let min_lease_s = crate::job_observer::MIN_LEASE_MS as f64 / 1000.0;
        if !(self.lease_s >= min_lease_s && self.lease_s <= 3600.0) {
            return Err(ConfigError::Invalid {
                field: "lease_s",
                message: format!("must be between {min_lease_s} and 3600 seconds"),
            });
        }
        if let Some(url) = &self.database_url {
            crate::store::check_database_url(url).map_err(|e| ConfigError::Invalid {
                field: "database_url",
                message: e.to_string(),
            })?;
        }
        if self.api_keys.iter().any(|k| k.key.len() < 8) {
            return Err(ConfigError::Invalid {
                field: "api_keys",
                message: "keys must have at least 8 characters".into(),
            });
        }
        Ok(())
    }

    /// The runtime configuration of the server.
    pub fn server_config(&self) -> super::Config {
        super::Config {
            bind: self.bind,
            data_dir: self.data_dir.clone(),
            database_url: self.database_url.clone(),
            workers: if self.workers == 0 {
                std::thread::available_parallelism().map_or(2, |n| n.get())
            } else {
                self.workers
            },
            job_body_limit: self.job_body_limit_mib << 20,
            upload_body_limit: self.upload_body_limit_mib << 20,
            api_keys: self.api_keys.clone(),
            store_reserve_bytes: self.store_reserve_mib << 20,
            lease_ms: (self.lease_s * 1000.0).round() as i64,
            job_threads: self.job_threads,
            serves: super::Serves::Api,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::result_large_err)] // figment::Jail's closure type
    fn file_then_environment_override_the_defaults() {
        let dir = std::env::temp_dir().join(format!("mammasim-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("c.toml");
        std::fs::write(
            &file,
            "workers = 3\nshutdown_grace_s = 5\n[[api_keys]]\nkey = \"abcdefgh\"\ntenant = \"t\"\n",
        )
        .unwrap();
        figment::Jail::expect_with(|jail| {
            jail.set_env("MAMMASIM_WORKERS", "7");
            let s = Settings::load(&file).map_err(|e| e.to_string())?;
            assert_eq!(s.workers, 7, "environment beats the file");
            assert_eq!(s.shutdown_grace_s, 5, "the file beats the default");
            assert_eq!(s.api_keys.len(), 1);
            assert_eq!(s.bind, Settings::default().bind);
            Ok(())
        });
        let missing = Settings::load(&dir.join("none.toml")).unwrap();
        assert_eq!(missing, Settings::default());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn non_loopback_needs_keys_and_log_format_is_checked() {
        let mut s = Settings {
            bind: "0.0.0.0:8080".parse().unwrap(),
            ..Default::default()
        };
        assert!(matches!(
            s.check(),
            Err(ConfigError::Invalid { field: "bind", .. })
        ));
        s.api_keys.push(ApiKey {
            key: "long-enough".into(),
            tenant: "a".into(),
        });
        assert!(s.check().is_ok());
        s.log_format = "xml".into();
        assert!(matches!(
            s.check(),
            Err(ConfigError::Invalid {
                field: "log_format",
                ..
            })
        ));
    }
}
