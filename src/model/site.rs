//! The ground under the vehicle and the sensor, as one type: a homogeneous
//! half space (Table 2 of the paper; Eq 11 holds there) or layers over a
//! half space (the full wave field of [`super::layered`] only).
//!
//! One type instead of a ground plus a separate list of layers means a
//! layered site cannot be computed as its half space by forgetting the
//! layers: every stage asks the site which it is.

use super::ground::Ground;
use super::layered::{Layer, LayeredGround};
use crate::Result;

/// A site: a half space, with or without layers over it (private fields:
/// built by [`Site::half_space`] or [`Site::layered`] from parts that were
/// checked by their own constructors).
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    layers: Vec<Layer>,
    half_space: Ground,
}

impl Site {
    /// A homogeneous half space (the paper's ground).
    pub fn half_space(ground: Ground) -> Site {
        Site {
            layers: Vec::new(),
            half_space: ground,
        }
    }

    /// Layers (from the surface down) over a half space; no layers is the
    /// homogeneous half space.
    pub fn layered(layers: Vec<Layer>, half_space: Ground) -> Site {
        Site { layers, half_space }
    }

    /// The half space (below any layers): the whole ground when homogeneous.
    pub fn ground(&self) -> &Ground {
        &self.half_space
    }

    /// The layers over the half space, from the surface down (empty when homogeneous).
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// True when there are layers over the half space.
    pub fn is_layered(&self) -> bool {
        !self.layers.is_empty()
    }

    /// The same site with loss factor γ in every layer and in the half
    /// space (checked: 0 ≤ γ < 1).
    pub fn with_loss_factor(&self, loss_factor: f64) -> Result<Site> {
        let layers = self
            .layers
            .iter()
            .map(|l| Layer::new(l.thickness_m, l.material.with_loss_factor(loss_factor)?))
            .collect::<Result<Vec<_>>>()?;
        Ok(Site {
            layers,
            half_space: self.half_space.with_loss_factor(loss_factor)?,
        })
    }

    /// The same site with loss factor γ in the half space only (checked).
    /// The half space's own γ leaves the site as it is (a sweep without
    /// `--loss-factor` passes it; on a constant-Q ground any other γ is
    /// refused).
    pub fn with_half_space_loss_factor(&self, loss_factor: f64) -> Result<Site> {
        if loss_factor == self.half_space.loss_factor() {
            return Ok(self.clone());
        }
        Ok(Site {
            layers: self.layers.clone(),
            half_space: self.half_space.with_loss_factor(loss_factor)?,
        })
    }

    /// The loss factor of the half space (of the whole ground when homogeneous).
    pub fn loss_factor(&self) -> f64 {
        self.half_space.loss_factor()
    }

    /// The layered system of the full wave field ([`super::layered`]).
    pub fn layered_ground(&self) -> LayeredGround {
        LayeredGround {
            layers: self.layers.clone(),
            half_space: self.half_space,
        }
    }
}

impl From<Ground> for Site {
    fn from(ground: Ground) -> Site {
        Site::half_space(ground)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A loss factor given to a layered site reaches every layer and the
    /// half space; the geometry and the elastic constants stay.
    #[test]
    fn loss_factor_reaches_every_layer() {
        let soft = Ground::new(1600.0, 1e7, 0.3, 0.02).unwrap();
        let rock = Ground::new(2200.0, 1e9, 0.25, 0.01).unwrap();
        let site = Site::layered(vec![Layer::new(3.0, soft).unwrap()], rock);
        let lossy = site.with_loss_factor(0.1).unwrap();
        assert_eq!(lossy.layers()[0].material.loss_factor(), 0.1);
        assert_eq!(lossy.ground().loss_factor(), 0.1);
        assert_eq!(lossy.layers()[0].thickness_m, 3.0);
        assert_eq!(lossy.ground().shear_modulus_pa(), 1e9);
        assert!(lossy.is_layered());
        assert!(site.with_loss_factor(1.0).is_err());
        assert!(!Site::from(rock).is_layered());
    }

    /// A layered site cannot be computed as its half space by mistake:
    /// `Scenario::new` chooses the full wave field for it, and Eq 11 on it
    /// is refused, naming the key.
    #[test]
    fn a_layered_site_is_never_its_half_space() {
        use crate::model::pipeline::{GreenFunction, Scenario};
        let (vehicle, _) = crate::config::load_vehicle("leopard1").unwrap();
        let soft = Ground::new(1600.0, 1e7, 0.3, 0.02).unwrap();
        let rock = Ground::new(2200.0, 1e9, 0.25, 0.01).unwrap();
        let site = Site::layered(vec![Layer::new(3.0, soft).unwrap()], rock);
        let sc = Scenario::new(vehicle, site, 20.0).unwrap();
        assert_eq!(sc.green, GreenFunction::Full);
        let e = sc
            .with_green(GreenFunction::Rayleigh)
            .validate()
            .unwrap_err();
        assert!(
            e.to_string().contains("green = rayleigh is not allowed"),
            "{e}"
        );
    }
}
