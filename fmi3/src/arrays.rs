//! The FMI 3.0 view of a model written for FMI 2.0 value references: each 3.0 variable
//! (scalar or array) with the 2.0 scalars it holds, and the per-element dependencies of
//! its ModelStructure, built once per instance from
//! [`modeldescription::fmi3::from_fmi2`].

use std::collections::HashMap;

use fmi_sys::fmi3 as sys3;
use modeldescription::fmi3::{Converted, Type3, TIME_VR};
use modeldescription::{BaseType, DependencyKind, ModelDescription};

/// One FMI 3.0 variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Var3 {
    /// Its name.
    pub name: String,
    /// Its type element.
    pub ty: Type3,
    /// The 2.0 value references of its elements in row-major order (empty for `time`).
    pub scalars: Vec<u32>,
    /// Whether it is an array (element indices start at 1) or a scalar (index 0).
    pub array: bool,
}

/// One dependency of one element of a dependent variable (fmi3GetVariableDependencies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dependency {
    /// The element of the dependent (1-based for arrays, 0 for a scalar).
    pub element_of_dependent: usize,
    /// The value reference of the independent variable.
    pub independent: u32,
    /// The element of the independent (1-based for arrays, 0 for a scalar).
    pub element_of_independent: usize,
    /// The kind (`fmi3DependencyKind`).
    pub kind: sys3::fmi3DependencyKind,
}

/// The 3.0 variables of one model by value reference, and the dependencies of its
/// outputs and state derivatives.
#[derive(Debug, Clone, Default)]
pub struct Arrays {
    vars: HashMap<u32, Var3>,
    types: Vec<Type3>,
    deps: HashMap<u32, Result<Vec<Dependency>, String>>,
}

fn kind3(k: Option<DependencyKind>) -> sys3::fmi3DependencyKind {
    match k {
        None | Some(DependencyKind::Dependent) => sys3::fmi3DependencyKind_fmi3Dependent,
        Some(DependencyKind::Constant) => sys3::fmi3DependencyKind_fmi3Constant,
        Some(DependencyKind::Fixed) => sys3::fmi3DependencyKind_fmi3Fixed,
        Some(DependencyKind::Tunable) => sys3::fmi3DependencyKind_fmi3Tunable,
        Some(DependencyKind::Discrete) => sys3::fmi3DependencyKind_fmi3Discrete,
    }
}

impl Arrays {
    /// The map of `conv` (the 3.0 form of `md2`), with the element dependencies taken
    /// from `md2`'s ModelStructure (one per 2.0 dependency, so they are exact per
    /// element).
    pub fn new(conv: &Converted, md2: &ModelDescription) -> Self {
        let mut a = Arrays::default();
        let mut element_of: HashMap<(BaseType, u32), (u32, usize)> = HashMap::new();
        for (vr3, scalars) in &conv.elements {
            let Some(v) = conv.md.variable_by_vr(*vr3) else {
                continue;
            };
            let array = !v.dimensions.is_empty();
            let base = match v.ty {
                Type3::Int32 => BaseType::Integer,
                Type3::Boolean => BaseType::Boolean,
                Type3::String => BaseType::String,
                _ => BaseType::Real,
            };
            for (k, &s) in scalars.iter().enumerate() {
                element_of.insert((base, s), (*vr3, if array { k + 1 } else { 0 }));
            }
            if !a.types.contains(&v.ty) {
                a.types.push(v.ty);
            }
            a.vars.insert(
                *vr3,
                Var3 {
                    name: v.name.clone(),
                    ty: v.ty,
                    scalars: scalars.clone(),
                    array,
                },
            );
        }
        let structure = &md2.model_structure;
        for u in structure.outputs.iter().chain(&structure.derivatives) {
            let Some(v2) = md2.model_variables.get(u.index.wrapping_sub(1)) else {
                continue;
            };
            let key = (v2.var_type.base_type(), v2.value_reference);
            let Some(&(dep_vr, dep_el)) = element_of.get(&key) else {
                continue;
            };
            let entry = a.deps.entry(dep_vr).or_insert_with(|| Ok(Vec::new()));
            let Some(list) = &u.dependencies else {
                *entry = Err(format!(
                    "the dependencies of `{}` are not declared",
                    v2.name
                ));
                continue;
            };
            let Ok(out) = entry else { continue };
            for (j, &d) in list.iter().enumerate() {
                let kind = u.dependencies_kind.as_ref().and_then(|k| k.get(j).copied());
                let Some(w) = md2.model_variables.get(d.wrapping_sub(1)) else {
                    continue;
                };
                if let Some(&(ind_vr, ind_el)) =
                    element_of.get(&(w.var_type.base_type(), w.value_reference))
                {
                    out.push(Dependency {
                        element_of_dependent: dep_el,
                        independent: ind_vr,
                        element_of_independent: ind_el,
                        kind: kind3(kind),
                    });
                }
            }
        }
        a
    }

    /// The variable `vr`, if declared.
    pub fn get(&self, vr: u32) -> Option<&Var3> {
        self.vars.get(&vr)
    }

    /// Whether any variable has type `ty`.
    pub fn declares(&self, ty: Type3) -> bool {
        self.types.contains(&ty)
    }

    /// The dependencies of the elements of `vr` (an output or a state derivative), or
    /// why there are none to give.
    pub fn dependencies(&self, vr: u32) -> Result<&[Dependency], String> {
        match self.deps.get(&vr) {
            Some(Ok(d)) => Ok(d),
            Some(Err(e)) => Err(e.clone()),
            None => Err(match self.vars.get(&vr) {
                Some(v) => format!(
                    "`{}` (vr {vr}) is neither an output nor a continuous-state derivative",
                    v.name
                ),
                None => format!("unknown value reference {vr}"),
            }),
        }
    }

    /// Whether `vr` is the independent variable `time`.
    pub fn is_time(vr: u32) -> bool {
        vr == TIME_VR
    }
}
