//! Which burn backend runs the networks. The code above this module never names a
//! backend: it only sees a [`Device`], so a GPU backend is one more arm here.

use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// A CPU backend compiled into this build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Backend {
    /// burn-flex, burn's current CPU backend (feature `flex`, on by default).
    Flex,
    /// burn-ndarray (feature `ndarray`), deprecated upstream, kept because the design
    /// names it.
    Ndarray,
}

impl Default for Backend {
    fn default() -> Self {
        if cfg!(feature = "flex") {
            Backend::Flex
        } else {
            Backend::Ndarray
        }
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "flex" => Ok(Backend::Flex),
            "ndarray" => Ok(Backend::Ndarray),
            other => Err(format!(
                "unknown backend `{other}`; expected flex or ndarray"
            )),
        }
    }
}

impl Backend {
    /// The plain (inference) device; call `.autodiff()` on it for training.
    pub fn device(self) -> Device {
        match self {
            #[cfg(feature = "flex")]
            Backend::Flex => Device::flex(),
            #[cfg(feature = "ndarray")]
            #[allow(deprecated)]
            Backend::Ndarray => Device::ndarray(),
            #[allow(unreachable_patterns)]
            other => panic!(
                "backend {other:?} is not compiled in; rebuild with `--features {}`",
                other.feature()
            ),
        }
    }

    /// Whether this build can run the backend.
    pub fn available(self) -> bool {
        match self {
            Backend::Flex => cfg!(feature = "flex"),
            Backend::Ndarray => cfg!(feature = "ndarray"),
        }
    }

    pub fn feature(self) -> &'static str {
        match self {
            Backend::Flex => "flex",
            Backend::Ndarray => "ndarray",
        }
    }
}
