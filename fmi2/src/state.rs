//! The FMI 2.0 state machines of Co-Simulation (FMI 2.0 §4.2.4, Fig. 8) and Model
//! Exchange (§3.2.3, Fig. 6), as one set of states.
//!
//! Each state is one bit; each function carries the mask of the states it may be called
//! in (the tables of the FMI 2.0 standard, the same ones Modelica's Reference-FMUs use)
//! and the interface types it belongs to (`Func::interfaces`). The two machines share
//! Instantiated, InitializationMode, Terminated, Error and Fatal; a Co-Simulation
//! instance never enters EventMode or ContinuousTimeMode, a Model Exchange instance never
//! enters the Step* states. A call outside its mask, or a function of the other interface
//! type, is an illegal call sequence: fmi2Error, logged, and the instance keeps its state.

use std::fmt;

/// One lifecycle state of an instance: the FMI 2.0 Co-Simulation and Model Exchange
/// states, and the FMI 3.0 ones that differ from them (the `fmi3` crate uses the same
/// type, so the guard, the FMU-state snapshots and the settability rules are shared).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum State {
    /// After fmi2Instantiate, before fmi2EnterInitializationMode.
    Instantiated = 1 << 0,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode = 1 << 1,
    /// Ready for fmi2DoStep.
    StepComplete = 1 << 2,
    /// An asynchronous step is running (never entered: steps are synchronous).
    StepInProgress = 1 << 3,
    /// A step returned fmi2Discard.
    StepFailed = 1 << 4,
    /// A step was cancelled (never entered).
    StepCanceled = 1 << 5,
    /// After fmi2Terminate.
    Terminated = 1 << 6,
    /// A function returned fmi2Error.
    Error = 1 << 7,
    /// A function returned fmi2Fatal: only fmi2FreeInstance is meaningful.
    Fatal = 1 << 8,
    /// Model Exchange: event mode (after initialization, fmi2EnterEventMode).
    EventMode = 1 << 9,
    /// Model Exchange: continuous-time mode (the importer integrates the states).
    ContinuousTimeMode = 1 << 10,
    /// FMI 3.0: configuration mode (structural parameters; entered by
    /// fmi3EnterConfigurationMode, which is refused: there are none).
    ConfigurationMode = 1 << 11,
    /// FMI 3.0 Co-Simulation: step mode, ready for fmi3DoStep (FMI 2.0's StepComplete).
    StepMode = 1 << 12,
}

/// The FMI interface type of an instance (fmi2Type at fmi2Instantiate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Co-Simulation: the FMU steps itself (fmi2DoStep).
    CoSimulation,
    /// Model Exchange: the importer integrates the continuous states.
    ModelExchange,
}

impl Interface {
    /// The name used in log messages.
    pub const fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }

    /// The state an instance enters at fmi2ExitInitializationMode.
    pub const fn after_initialization(self) -> State {
        match self {
            Interface::CoSimulation => State::StepComplete,
            Interface::ModelExchange => State::EventMode,
        }
    }

    const fn bit(self) -> u8 {
        match self {
            Interface::CoSimulation => CS,
            Interface::ModelExchange => ME,
        }
    }
}

const CS: u8 = 1;
const ME: u8 = 2;

impl State {
    /// The state's bit.
    pub const fn bit(self) -> u32 {
        self as u32
    }

    /// The state whose bit is `bit` (None for anything else).
    pub fn from_bit(bit: u32) -> Option<State> {
        [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::StepInProgress,
            State::StepFailed,
            State::StepCanceled,
            State::Terminated,
            State::Error,
            State::Fatal,
            State::EventMode,
            State::ContinuousTimeMode,
            State::ConfigurationMode,
            State::StepMode,
        ]
        .into_iter()
        .find(|s| s.bit() == bit)
    }

    /// The spelling used in log messages.
    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
            State::EventMode => "EventMode",
            State::ContinuousTimeMode => "ContinuousTimeMode",
            State::ConfigurationMode => "ConfigurationMode",
            State::StepMode => "StepMode",
        }
    }

    /// Whether an instance of interface type `i` can be in this state.
    pub const fn belongs_to(self, i: Interface) -> bool {
        match self {
            State::StepComplete
            | State::StepInProgress
            | State::StepFailed
            | State::StepCanceled
            | State::StepMode => matches!(i, Interface::CoSimulation),
            State::EventMode | State::ContinuousTimeMode => matches!(i, Interface::ModelExchange),
            _ => true,
        }
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

const INST: u32 = State::Instantiated.bit();
const INIT: u32 = State::InitializationMode.bit();
const STEP: u32 = State::StepComplete.bit();
const PROG: u32 = State::StepInProgress.bit();
const FAIL: u32 = State::StepFailed.bit();
const CANC: u32 = State::StepCanceled.bit();
const TERM: u32 = State::Terminated.bit();
const ERR: u32 = State::Error.bit();
const FAT: u32 = State::Fatal.bit();
const EVT: u32 = State::EventMode.bit();
const CTM: u32 = State::ContinuousTimeMode.bit();

/// What the guard ([`crate::abi::guard_with`]) needs to know about one ABI function of
/// either standard version: its C name, its interface types, its allowed states and what
/// its failure does to the instance's state. [`Func`] is FMI 2.0's; the `fmi3` crate has
/// its own.
pub trait Function: Copy + PartialEq + 'static {
    /// The C name, for log messages.
    fn name(self) -> &'static str;
    /// Whether the function is part of interface type `i`.
    fn belongs_to(self, i: Interface) -> bool;
    /// Whether the function may be called in `state`.
    fn allowed_in(self, state: State) -> bool;
    /// Whether it frees the instance (an error of it leaves the state alone).
    fn frees_instance(self) -> bool;
    /// The state a Discard of this function moves the instance to (None: unchanged).
    fn state_after_discard(self) -> Option<State>;
}

impl Function for Func {
    fn name(self) -> &'static str {
        Func::name(self)
    }
    fn belongs_to(self, i: Interface) -> bool {
        Func::belongs_to(self, i)
    }
    fn allowed_in(self, state: State) -> bool {
        Func::allowed_in(self, state)
    }
    fn frees_instance(self) -> bool {
        self == Func::FreeInstance
    }
    fn state_after_discard(self) -> Option<State> {
        (self == Func::DoStep).then_some(State::StepFailed)
    }
}

/// Every FMI 2.0 function that takes an instance, with its allowed-state mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    /// `fmi2SetDebugLogging`: switches log categories on or off.
    SetDebugLogging,
    /// `fmi2FreeInstance`: releases the instance and everything it owns.
    FreeInstance,
    /// `fmi2SetupExperiment`: sets the start time, stop time and tolerance before initialization.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`: starts initialization (parameters still settable).
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`: ends initialization: the model is built and ready to step.
    ExitInitializationMode,
    /// `fmi2Terminate`: ends the simulation run; values can still be read.
    Terminate,
    /// `fmi2Reset`: returns the instance to the state right after instantiation.
    Reset,
    /// `fmi2GetReal`: reads Real variables by value reference.
    GetReal,
    /// `fmi2GetInteger`: reads Integer variables by value reference.
    GetInteger,
    /// `fmi2GetBoolean`: reads Boolean variables by value reference.
    GetBoolean,
    /// `fmi2GetString`: reads String variables by value reference.
    GetString,
    /// `fmi2SetReal`: writes Real inputs or parameters by value reference.
    SetReal,
    /// `fmi2SetInteger`: writes Integer inputs or parameters by value reference.
    SetInteger,
    /// `fmi2SetBoolean`: writes Boolean inputs or parameters by value reference.
    SetBoolean,
    /// `fmi2SetString`: writes String inputs or parameters by value reference.
    SetString,
    /// `fmi2GetFMUstate`: takes a snapshot of the instance's state.
    GetFMUstate,
    /// `fmi2SetFMUstate`: restores a snapshot taken by fmi2GetFMUstate.
    SetFMUstate,
    /// `fmi2FreeFMUstate`: releases a snapshot.
    FreeFMUstate,
    /// `fmi2SerializedFMUstateSize`: the byte size of a snapshot's serialized form.
    SerializedFMUstateSize,
    /// `fmi2SerializeFMUstate`: writes a snapshot into the importer's byte buffer.
    SerializeFMUstate,
    /// `fmi2DeSerializeFMUstate`: rebuilds a snapshot from serialized bytes.
    DeSerializeFMUstate,
    /// `fmi2GetDirectionalDerivative`: partial derivatives (unsupported: fmi2Error).
    GetDirectionalDerivative,
    /// `fmi2SetRealInputDerivatives`: input derivatives for interpolation (unsupported).
    SetRealInputDerivatives,
    /// `fmi2GetRealOutputDerivatives`: output derivatives for extrapolation (unsupported).
    GetRealOutputDerivatives,
    /// `fmi2DoStep`: advances the slave by one communication step.
    DoStep,
    /// `fmi2CancelStep`: cancels an asynchronous step (steps are synchronous: never in progress).
    CancelStep,
    /// `fmi2GetStatus`: queries the status of an asynchronous step.
    GetStatus,
    /// `fmi2GetRealStatus`: queries a Real status value (e.g. the last successful time).
    GetRealStatus,
    /// `fmi2GetIntegerStatus`: queries an Integer status value.
    GetIntegerStatus,
    /// `fmi2GetBooleanStatus`: queries a Boolean status value (e.g. terminated).
    GetBooleanStatus,
    /// `fmi2GetStringStatus`: queries a String status value (e.g. pending-step text).
    GetStringStatus,
    /// `fmi2SetTime` (Model Exchange): the time of the next evaluation.
    SetTime,
    /// `fmi2SetContinuousStates` (Model Exchange): the state vector x.
    SetContinuousStates,
    /// `fmi2EnterEventMode` (Model Exchange): from continuous-time to event mode.
    EnterEventMode,
    /// `fmi2NewDiscreteStates` (Model Exchange): one event iteration.
    NewDiscreteStates,
    /// `fmi2EnterContinuousTimeMode` (Model Exchange): from event to continuous-time mode.
    EnterContinuousTimeMode,
    /// `fmi2CompletedIntegratorStep` (Model Exchange): the integrator accepted a step.
    CompletedIntegratorStep,
    /// `fmi2GetDerivatives` (Model Exchange): the state derivatives dx/dt.
    GetDerivatives,
    /// `fmi2GetEventIndicators` (Model Exchange): the event indicators (none here).
    GetEventIndicators,
    /// `fmi2GetContinuousStates` (Model Exchange): the state vector x.
    GetContinuousStates,
    /// `fmi2GetNominalsOfContinuousStates` (Model Exchange): the states' nominal values.
    GetNominalsOfContinuousStates,
}

impl Func {
    /// The C name of the function, for log messages.
    pub const fn name(self) -> &'static str {
        match self {
            Func::SetDebugLogging => "fmi2SetDebugLogging",
            Func::FreeInstance => "fmi2FreeInstance",
            Func::SetupExperiment => "fmi2SetupExperiment",
            Func::EnterInitializationMode => "fmi2EnterInitializationMode",
            Func::ExitInitializationMode => "fmi2ExitInitializationMode",
            Func::Terminate => "fmi2Terminate",
            Func::Reset => "fmi2Reset",
            Func::GetReal => "fmi2GetReal",
            Func::GetInteger => "fmi2GetInteger",
            Func::GetBoolean => "fmi2GetBoolean",
            Func::GetString => "fmi2GetString",
            Func::SetReal => "fmi2SetReal",
            Func::SetInteger => "fmi2SetInteger",
            Func::SetBoolean => "fmi2SetBoolean",
            Func::SetString => "fmi2SetString",
            Func::GetFMUstate => "fmi2GetFMUstate",
            Func::SetFMUstate => "fmi2SetFMUstate",
            Func::FreeFMUstate => "fmi2FreeFMUstate",
            Func::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Func::SerializeFMUstate => "fmi2SerializeFMUstate",
            Func::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Func::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Func::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Func::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Func::DoStep => "fmi2DoStep",
            Func::CancelStep => "fmi2CancelStep",
            Func::GetStatus => "fmi2GetStatus",
            Func::GetRealStatus => "fmi2GetRealStatus",
            Func::GetIntegerStatus => "fmi2GetIntegerStatus",
            Func::GetBooleanStatus => "fmi2GetBooleanStatus",
            Func::GetStringStatus => "fmi2GetStringStatus",
            Func::SetTime => "fmi2SetTime",
            Func::SetContinuousStates => "fmi2SetContinuousStates",
            Func::EnterEventMode => "fmi2EnterEventMode",
            Func::NewDiscreteStates => "fmi2NewDiscreteStates",
            Func::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Func::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Func::GetDerivatives => "fmi2GetDerivatives",
            Func::GetEventIndicators => "fmi2GetEventIndicators",
            Func::GetContinuousStates => "fmi2GetContinuousStates",
            Func::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// The interface types the function belongs to (a bit set of Co-Simulation and
    /// Model Exchange); see [`Func::belongs_to`].
    const fn interfaces(self) -> u8 {
        match self {
            Func::SetRealInputDerivatives
            | Func::GetRealOutputDerivatives
            | Func::DoStep
            | Func::CancelStep
            | Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => CS,
            Func::SetTime
            | Func::SetContinuousStates
            | Func::EnterEventMode
            | Func::NewDiscreteStates
            | Func::EnterContinuousTimeMode
            | Func::CompletedIntegratorStep
            | Func::GetDerivatives
            | Func::GetEventIndicators
            | Func::GetContinuousStates
            | Func::GetNominalsOfContinuousStates => ME,
            _ => CS | ME,
        }
    }

    /// Whether the function is part of interface type `i` (the common functions are
    /// part of both).
    pub const fn belongs_to(self, i: Interface) -> bool {
        self.interfaces() & i.bit() != 0
    }

    /// The states in which the function may be called (the FMI 2.0 Co-Simulation and
    /// Model Exchange tables; the ME states only ever occur in ME instances).
    pub const fn mask(self) -> u32 {
        match self {
            Func::SetDebugLogging => {
                INST | INIT | EVT | CTM | STEP | PROG | FAIL | CANC | TERM | ERR
            }
            Func::FreeInstance | Func::Reset => {
                INST | INIT | EVT | CTM | STEP | FAIL | CANC | TERM | ERR | FAT
            }
            Func::SetupExperiment | Func::EnterInitializationMode => INST,
            Func::ExitInitializationMode => INIT,
            Func::Terminate => EVT | CTM | STEP | FAIL,
            Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => {
                INIT | EVT | CTM | STEP | FAIL | CANC | TERM | ERR
            }
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => {
                INST | INIT | EVT | CTM | STEP
            }
            Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => {
                INST | INIT | EVT | CTM | STEP | FAIL | CANC | TERM | ERR
            }
            Func::GetDirectionalDerivative => INIT | EVT | CTM | STEP | FAIL | CANC | TERM | ERR,
            Func::SetRealInputDerivatives => INST | INIT | STEP,
            Func::GetRealOutputDerivatives => STEP | FAIL | CANC | TERM | ERR,
            Func::DoStep => STEP,
            Func::CancelStep => PROG,
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => STEP | PROG | FAIL | TERM,
            Func::SetTime => EVT | CTM,
            Func::SetContinuousStates => CTM,
            Func::EnterEventMode => EVT | CTM,
            Func::NewDiscreteStates | Func::EnterContinuousTimeMode => EVT,
            Func::CompletedIntegratorStep => CTM,
            Func::GetDerivatives | Func::GetEventIndicators | Func::GetContinuousStates => {
                INIT | EVT | CTM | TERM | ERR
            }
            Func::GetNominalsOfContinuousStates => INST | EVT | CTM | TERM | ERR,
        }
    }

    /// Whether the function may be called in `state`.
    pub const fn allowed_in(self, state: State) -> bool {
        self.mask() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_follow_the_standard() {
        assert!(Func::DoStep.allowed_in(State::StepComplete));
        assert!(!Func::DoStep.allowed_in(State::Instantiated));
        assert!(!Func::DoStep.allowed_in(State::InitializationMode));
        assert!(!Func::DoStep.allowed_in(State::Terminated));
        assert!(Func::SetReal.allowed_in(State::Instantiated));
        assert!(!Func::SetReal.allowed_in(State::Terminated));
        assert!(!Func::GetReal.allowed_in(State::Instantiated));
        assert!(Func::GetReal.allowed_in(State::Error));
        assert!(Func::FreeInstance.allowed_in(State::Fatal));
        assert!(!Func::SetDebugLogging.allowed_in(State::Fatal));
        assert!(!Func::Terminate.allowed_in(State::InitializationMode));
        assert!(Func::ExitInitializationMode.allowed_in(State::InitializationMode));
        assert_eq!(State::from_bit(State::Error.bit()), Some(State::Error));
        assert_eq!(State::from_bit(3), None);
    }

    #[test]
    fn model_exchange_masks_follow_the_standard() {
        assert!(Func::SetContinuousStates.allowed_in(State::ContinuousTimeMode));
        assert!(!Func::SetContinuousStates.allowed_in(State::EventMode));
        assert!(Func::NewDiscreteStates.allowed_in(State::EventMode));
        assert!(!Func::CompletedIntegratorStep.allowed_in(State::EventMode));
        assert!(Func::Terminate.allowed_in(State::ContinuousTimeMode));
        assert!(Func::GetFMUstate.allowed_in(State::EventMode));
        assert!(Func::DoStep.belongs_to(Interface::CoSimulation));
        assert!(!Func::DoStep.belongs_to(Interface::ModelExchange));
        assert!(!Func::GetDerivatives.belongs_to(Interface::CoSimulation));
        assert!(Func::GetReal.belongs_to(Interface::ModelExchange));
        assert!(!State::StepComplete.belongs_to(Interface::ModelExchange));
        assert!(State::Terminated.belongs_to(Interface::ModelExchange));
        assert_eq!(
            Interface::ModelExchange.after_initialization(),
            State::EventMode
        );
    }
}
