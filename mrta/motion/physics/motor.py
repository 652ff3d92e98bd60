"""Pure DC-motor and battery laws (no PyBullet): what a battery-powered wheel can deliver.

Motor (MuJoCo's ``dcmotor`` without inductance), seen at the wheel with its gearbox:
``tau = (Kt / R) * (V - Ke * omega)``, limited to ``max_torque`` (the driver's current
limit, ``Kt * i_max``). Battery (Gazebo's linear battery): open-circuit voltage
``e0 + e1 * (1 - q / c)`` with ``q`` the charge drawn (A s) and ``c`` the capacity (A s),
terminal voltage ``V = e0 + e1 * (1 - q / c) - r * i``. The charge drawn grows with the
motors' currents ``|tau| / Kt`` and a constant electronics current, so a robot on a small
battery slows down over an episode: its top wheel speed is ``V / Ke``.

Units: V, A, ohm, A s, N m, rad/s, s.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class DCMotor:
    """A permanent-magnet DC wheel motor (gearbox included).

    kt: torque constant, N m/A; ke: back-EMF constant, V s/rad; resistance: winding
    resistance, ohm; max_torque: current-limited torque, N m. Defaults: 12 V gives a
    no-load speed of 30 rad/s (the URDF's wheel velocity limit) and 0.2 N m at the
    nominal 20 rad/s (1 m/s with r = 0.05 m).
    """

    kt: float = 0.4
    ke: float = 0.4
    resistance: float = 8.0
    max_torque: float = 0.25

    def torque_limit(self, voltage: float, omega: float, target: float) -> float:
        """Largest torque (N m, >= 0) the motor can apply at wheel speed ``omega`` rad/s
        toward wheel speed ``target`` rad/s on a supply of ``voltage`` V.

        Driving (``target`` beyond ``omega`` in the direction of motion):
        ``(Kt/R)(V - Ke|omega|)``, zero at the no-load speed ``V/Ke``; braking or reversing
        (the driver reverses the voltage): ``(Kt/R)(V + Ke|omega|)``; both capped at
        ``max_torque``.
        """
        k = self.kt / self.resistance
        speed = abs(omega)
        driving = (target > omega >= 0.0) or (target < omega <= 0.0)
        tau = k * (voltage - self.ke * speed) if driving else k * (voltage + self.ke * speed)
        if tau < 0.0:
            return 0.0
        return tau if tau < self.max_torque else self.max_torque

    def current(self, torque: float) -> float:
        """Current (A) drawn to apply ``torque`` N m."""
        return abs(torque) / self.kt


@dataclass(frozen=True, slots=True)
class LinearBattery:
    """Gazebo's linear battery: e0, e1 in V, capacity in A s, internal resistance in ohm."""

    capacity: float
    e0: float = 5.0
    e1: float = 7.0
    resistance: float = 0.2

    def voltage(self, charge_drawn: float, current: float) -> float:
        """Terminal voltage (V) after ``charge_drawn`` A s, delivering ``current`` A
        (the state of charge is clipped to [0, 1]; never below 0 V)."""
        soc = 1.0 - min(max(charge_drawn / self.capacity, 0.0), 1.0)
        return max(self.e0 + self.e1 * soc - self.resistance * current, 0.0)


class BatteryDrive:
    """State of one robot's battery and its two wheel motors.

    ``electronics_current`` (A) is drawn whenever time passes (computer, sensors).
    Call :meth:`update` once per control period with the wheels' measured speeds and
    applied torques: it integrates the charge and returns each wheel's torque limit.
    """

    __slots__ = ("battery", "motor", "electronics_current", "charge", "current")

    def __init__(self, battery: LinearBattery, motor: DCMotor | None = None,
                 electronics_current: float = 1.0) -> None:
        self.battery = battery
        self.motor = motor or DCMotor()
        self.electronics_current = electronics_current
        self.charge = 0.0  # A s drawn so far
        self.current = electronics_current  # A drawn during the last period

    @property
    def voltage(self) -> float:
        """Terminal voltage (V) at the last period's current."""
        return self.battery.voltage(self.charge, self.current)

    def update(self, omegas: tuple[float, float], torques: tuple[float, float],
               targets: tuple[float, float], dt: float) -> tuple[float, float]:
        """Integrate ``dt`` s at the last period's current, then the torque limits (N m)
        of (left, right) from the measured wheel speeds (rad/s) toward their targets."""
        motor = self.motor
        self.charge += self.current * dt
        self.current = self.electronics_current + motor.current(torques[0]) + motor.current(torques[1])
        v = self.battery.voltage(self.charge, self.current)
        return (motor.torque_limit(v, omegas[0], targets[0]),
                motor.torque_limit(v, omegas[1], targets[1]))
