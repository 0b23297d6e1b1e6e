//! The FMI 3.0 functions with their allowed states and interface types (FMI 3.0 §3.2 and
//! §4.2, the state tables the Reference-FMUs use), as a [`Function`] for the shared
//! guard. The states are [`fmi2::state::State`]: FMI 3.0's StepMode and
//! ConfigurationMode are among them, the others share FMI 2.0's names. Clocked
//! (Scheduled Execution), intermediate-update and reconfiguration states are never
//! entered: this layer offers neither.

use fmi2::state::{Function, Interface, State};

const INST: u32 = State::Instantiated.bit();
const CONF: u32 = State::ConfigurationMode.bit();
const INIT: u32 = State::InitializationMode.bit();
const EVT: u32 = State::EventMode.bit();
const CTM: u32 = State::ContinuousTimeMode.bit();
const STEP: u32 = State::StepMode.bit();
const TERM: u32 = State::Terminated.bit();
const ERR: u32 = State::Error.bit();
const FAT: u32 = State::Fatal.bit();

const CS: u8 = 1;
const ME: u8 = 2;

const ALIVE: u32 = INST | CONF | INIT | EVT | CTM | STEP | TERM | ERR;
const GETTABLE: u32 = INIT | EVT | CTM | STEP | TERM | ERR;
const SETTABLE: u32 = INST | CONF | INIT | EVT | CTM | STEP;
const SNAPSHOT: u32 = INST | INIT | EVT | CTM | STEP | TERM | ERR;

/// Every FMI 3.0 function that takes an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func3 {
    /// `fmi3SetDebugLogging`.
    SetDebugLogging,
    /// `fmi3FreeInstance`.
    FreeInstance,
    /// `fmi3EnterInitializationMode` (with the experiment's times and tolerance).
    EnterInitializationMode,
    /// `fmi3ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi3EnterEventMode` (Model Exchange; Co-Simulation only with event mode, not
    /// offered).
    EnterEventMode,
    /// `fmi3Terminate`.
    Terminate,
    /// `fmi3Reset`.
    Reset,
    /// `fmi3GetFloat32` … `fmi3GetString`, `fmi3GetBinary`: one per type.
    Get(crate::abi::Type),
    /// `fmi3SetFloat32` … `fmi3SetString`, `fmi3SetBinary`: one per type.
    Set(crate::abi::Type),
    /// `fmi3GetClock` (no clocks are declared).
    GetClock,
    /// `fmi3SetClock` (no clocks are declared).
    SetClock,
    /// `fmi3GetNumberOfVariableDependencies`.
    GetNumberOfVariableDependencies,
    /// `fmi3GetVariableDependencies`.
    GetVariableDependencies,
    /// `fmi3GetFMUState`.
    GetFMUState,
    /// `fmi3SetFMUState`.
    SetFMUState,
    /// `fmi3FreeFMUState`.
    FreeFMUState,
    /// `fmi3SerializedFMUStateSize`.
    SerializedFMUStateSize,
    /// `fmi3SerializeFMUState`.
    SerializeFMUState,
    /// `fmi3DeserializeFMUState`.
    DeserializeFMUState,
    /// `fmi3GetDirectionalDerivative`.
    GetDirectionalDerivative,
    /// `fmi3GetAdjointDerivative`.
    GetAdjointDerivative,
    /// `fmi3EnterConfigurationMode` (no structural parameters: refused).
    EnterConfigurationMode,
    /// `fmi3ExitConfigurationMode` (ConfigurationMode is never entered).
    ExitConfigurationMode,
    /// `fmi3GetIntervalDecimal`, `…Fraction`, `fmi3GetShift…`, `fmi3SetInterval…`,
    /// `fmi3SetShift…` (no clocks).
    ClockProperty(&'static str),
    /// `fmi3EvaluateDiscreteStates` (not offered).
    EvaluateDiscreteStates,
    /// `fmi3UpdateDiscreteStates`.
    UpdateDiscreteStates,
    /// `fmi3EnterContinuousTimeMode` (Model Exchange).
    EnterContinuousTimeMode,
    /// `fmi3CompletedIntegratorStep` (Model Exchange).
    CompletedIntegratorStep,
    /// `fmi3SetTime` (Model Exchange).
    SetTime,
    /// `fmi3SetContinuousStates` (Model Exchange).
    SetContinuousStates,
    /// `fmi3GetContinuousStateDerivatives` (Model Exchange).
    GetContinuousStateDerivatives,
    /// `fmi3GetEventIndicators` (Model Exchange; there are none).
    GetEventIndicators,
    /// `fmi3GetContinuousStates` (Model Exchange).
    GetContinuousStates,
    /// `fmi3GetNominalsOfContinuousStates` (Model Exchange).
    GetNominalsOfContinuousStates,
    /// `fmi3GetNumberOfEventIndicators` (Model Exchange).
    GetNumberOfEventIndicators,
    /// `fmi3GetNumberOfContinuousStates` (Model Exchange).
    GetNumberOfContinuousStates,
    /// `fmi3EnterStepMode` (Co-Simulation with event mode, not offered: EventMode is
    /// never entered by a Co-Simulation instance).
    EnterStepMode,
    /// `fmi3GetOutputDerivatives` (maxOutputDerivativeOrder = 0: refused).
    GetOutputDerivatives,
    /// `fmi3DoStep`.
    DoStep,
    /// `fmi3ActivateModelPartition` (Scheduled Execution, not offered: no instance
    /// has it).
    ActivateModelPartition,
}

impl Func3 {
    /// The C name, for log messages.
    pub const fn name(self) -> &'static str {
        match self {
            Func3::SetDebugLogging => "fmi3SetDebugLogging",
            Func3::FreeInstance => "fmi3FreeInstance",
            Func3::EnterInitializationMode => "fmi3EnterInitializationMode",
            Func3::ExitInitializationMode => "fmi3ExitInitializationMode",
            Func3::EnterEventMode => "fmi3EnterEventMode",
            Func3::Terminate => "fmi3Terminate",
            Func3::Reset => "fmi3Reset",
            Func3::Get(t) => t.get_name(),
            Func3::Set(t) => t.set_name(),
            Func3::GetClock => "fmi3GetClock",
            Func3::SetClock => "fmi3SetClock",
            Func3::GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
            Func3::GetVariableDependencies => "fmi3GetVariableDependencies",
            Func3::GetFMUState => "fmi3GetFMUState",
            Func3::SetFMUState => "fmi3SetFMUState",
            Func3::FreeFMUState => "fmi3FreeFMUState",
            Func3::SerializedFMUStateSize => "fmi3SerializedFMUStateSize",
            Func3::SerializeFMUState => "fmi3SerializeFMUState",
            Func3::DeserializeFMUState => "fmi3DeserializeFMUState",
            Func3::GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            Func3::GetAdjointDerivative => "fmi3GetAdjointDerivative",
            Func3::EnterConfigurationMode => "fmi3EnterConfigurationMode",
            Func3::ExitConfigurationMode => "fmi3ExitConfigurationMode",
            Func3::ClockProperty(n) => n,
            Func3::EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
            Func3::UpdateDiscreteStates => "fmi3UpdateDiscreteStates",
            Func3::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            Func3::CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            Func3::SetTime => "fmi3SetTime",
            Func3::SetContinuousStates => "fmi3SetContinuousStates",
            Func3::GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives",
            Func3::GetEventIndicators => "fmi3GetEventIndicators",
            Func3::GetContinuousStates => "fmi3GetContinuousStates",
            Func3::GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            Func3::GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
            Func3::GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            Func3::EnterStepMode => "fmi3EnterStepMode",
            Func3::GetOutputDerivatives => "fmi3GetOutputDerivatives",
            Func3::DoStep => "fmi3DoStep",
            Func3::ActivateModelPartition => "fmi3ActivateModelPartition",
        }
    }

    /// The interface types the function belongs to (a bit set of Co-Simulation and
    /// Model Exchange; none for the Scheduled Execution function).
    const fn interfaces(self) -> u8 {
        match self {
            Func3::SetDebugLogging => CS | ME,
            Func3::FreeInstance => CS | ME,
            Func3::EnterInitializationMode => CS | ME,
            Func3::ExitInitializationMode => CS | ME,
            Func3::EnterEventMode => ME,
            Func3::Terminate => CS | ME,
            Func3::Reset => CS | ME,
            Func3::Get(_) => CS | ME,
            Func3::Set(_) => CS | ME,
            Func3::GetClock => CS | ME,
            Func3::SetClock => CS | ME,
            Func3::GetNumberOfVariableDependencies => CS | ME,
            Func3::GetVariableDependencies => CS | ME,
            Func3::GetFMUState => CS | ME,
            Func3::SetFMUState => CS | ME,
            Func3::FreeFMUState => CS | ME,
            Func3::SerializedFMUStateSize => CS | ME,
            Func3::SerializeFMUState => CS | ME,
            Func3::DeserializeFMUState => CS | ME,
            Func3::GetDirectionalDerivative => CS | ME,
            Func3::GetAdjointDerivative => CS | ME,
            Func3::EnterConfigurationMode => CS | ME,
            Func3::ExitConfigurationMode => CS | ME,
            Func3::ClockProperty(_) => CS | ME,
            Func3::EvaluateDiscreteStates => CS | ME,
            Func3::UpdateDiscreteStates => CS | ME,
            Func3::EnterContinuousTimeMode => ME,
            Func3::CompletedIntegratorStep => ME,
            Func3::SetTime => ME,
            Func3::SetContinuousStates => ME,
            Func3::GetContinuousStateDerivatives => ME,
            Func3::GetEventIndicators => ME,
            Func3::GetContinuousStates => ME,
            Func3::GetNominalsOfContinuousStates => ME,
            Func3::GetNumberOfEventIndicators => ME,
            Func3::GetNumberOfContinuousStates => ME,
            Func3::EnterStepMode => CS,
            Func3::GetOutputDerivatives => CS,
            Func3::DoStep => CS,
            Func3::ActivateModelPartition => 0,
        }
    }

    /// The states in which the function may be called.
    pub const fn mask(self) -> u32 {
        match self {
            Func3::SetDebugLogging => ALIVE,
            Func3::FreeInstance => ALIVE | FAT,
            Func3::EnterInitializationMode => INST,
            Func3::ExitInitializationMode => INIT,
            Func3::EnterEventMode => CTM,
            Func3::Terminate => EVT | CTM | STEP,
            Func3::Reset => ALIVE,
            Func3::Get(_) => GETTABLE,
            Func3::Set(_) => SETTABLE,
            Func3::GetClock => GETTABLE,
            Func3::SetClock => SETTABLE,
            Func3::GetNumberOfVariableDependencies => ALIVE,
            Func3::GetVariableDependencies => ALIVE,
            Func3::GetFMUState => SNAPSHOT,
            Func3::SetFMUState => SNAPSHOT,
            Func3::FreeFMUState => SNAPSHOT,
            Func3::SerializedFMUStateSize => SNAPSHOT,
            Func3::SerializeFMUState => SNAPSHOT,
            Func3::DeserializeFMUState => SNAPSHOT,
            Func3::GetDirectionalDerivative => GETTABLE,
            Func3::GetAdjointDerivative => GETTABLE,
            Func3::EnterConfigurationMode => INST | STEP | EVT,
            Func3::ExitConfigurationMode => CONF,
            Func3::ClockProperty(_) => ALIVE,
            Func3::EvaluateDiscreteStates => EVT,
            Func3::UpdateDiscreteStates => EVT,
            Func3::EnterContinuousTimeMode => EVT,
            Func3::CompletedIntegratorStep => CTM,
            Func3::SetTime => EVT | CTM,
            Func3::SetContinuousStates => CTM,
            Func3::GetContinuousStateDerivatives => INIT | EVT | CTM | TERM | ERR,
            Func3::GetEventIndicators => INIT | EVT | CTM | TERM | ERR,
            Func3::GetContinuousStates => INIT | EVT | CTM | TERM | ERR,
            Func3::GetNominalsOfContinuousStates => INST | EVT | CTM | TERM | ERR,
            Func3::GetNumberOfEventIndicators => ALIVE,
            Func3::GetNumberOfContinuousStates => ALIVE,
            Func3::EnterStepMode => EVT,
            Func3::GetOutputDerivatives => STEP | TERM | ERR,
            Func3::DoStep => STEP,
            Func3::ActivateModelPartition => 0,
        }
    }
}

impl Function for Func3 {
    fn name(self) -> &'static str {
        Func3::name(self)
    }
    fn belongs_to(self, i: Interface) -> bool {
        let bit = match i {
            Interface::CoSimulation => CS,
            Interface::ModelExchange => ME,
        };
        self.interfaces() & bit != 0
    }
    fn allowed_in(self, state: State) -> bool {
        self.mask() & state.bit() != 0
    }
    fn frees_instance(self) -> bool {
        self == Func3::FreeInstance
    }
    fn state_after_discard(self) -> Option<State> {
        None
    }
}

/// The lifecycle states an FMI 3.0 FMU state can be taken in (those of
/// fmi3GetFMUState), for the shared serialization.
pub fn snapshot_state(state: State) -> bool {
    Func3::GetFMUState.allowed_in(state)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_follow_the_standard() {
        assert!(Func3::DoStep.allowed_in(State::StepMode));
        assert!(!Func3::DoStep.allowed_in(State::StepComplete));
        assert!(!Func3::DoStep.belongs_to(Interface::ModelExchange));
        assert!(Func3::SetContinuousStates.allowed_in(State::ContinuousTimeMode));
        assert!(!Func3::SetContinuousStates.belongs_to(Interface::CoSimulation));
        assert!(Func3::FreeInstance.allowed_in(State::Fatal));
        assert!(!Func3::Reset.allowed_in(State::Fatal));
        assert!(!Func3::ActivateModelPartition.belongs_to(Interface::CoSimulation));
        assert!(!Func3::ActivateModelPartition.belongs_to(Interface::ModelExchange));
        assert!(snapshot_state(State::StepMode));
        assert!(!snapshot_state(State::StepComplete));
        assert!(!snapshot_state(State::Fatal));
        assert_eq!(
            Func3::Get(crate::abi::Type::Float64).name(),
            "fmi3GetFloat64"
        );
    }
}
